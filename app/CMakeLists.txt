find_package(nlohmann_json 3.10 REQUIRED)

add_executable(convexstitch_cli
  main.cc
  cli_util.cc
  correspondences.cc
  homography_command.cc
  match_command.cc
  stitch_command.cc
  run_outputs.cc)
set_target_properties(convexstitch_cli PROPERTIES OUTPUT_NAME convexstitch)
target_link_libraries(convexstitch_cli PRIVATE convexstitch::convexstitch nlohmann_json::nlohmann_json)
convexstitch_set_warnings(convexstitch_cli)
install(TARGETS convexstitch_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
