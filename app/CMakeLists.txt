find_package(nlohmann_json 3.10 REQUIRED)
# Command-line parsing (header-only; Debian's libcli11-dev).
find_package(CLI11 CONFIG REQUIRED)

add_executable(convexstitch_cli
  main.cc
  cli_util.cc
  option_table.cc
  correspondences.cc
  homography_command.cc
  match_command.cc
  stitch_options.cc
  stitch_job.cc
  progress_printer.cc
  file_sink.cc
  report_json.cc
  project_json.cc
  compose_command.cc
  pto_command.cc
  run_outputs.cc
  stitch_command.cc
  batch_command.cc
  compare_command.cc)
set_target_properties(convexstitch_cli PROPERTIES OUTPUT_NAME convexstitch)
target_link_libraries(convexstitch_cli PRIVATE convexstitch::convexstitch nlohmann_json::nlohmann_json
                                               CLI11::CLI11)
convexstitch_set_warnings(convexstitch_cli)
install(TARGETS convexstitch_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
