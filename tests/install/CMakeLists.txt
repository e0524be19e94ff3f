# Installs the build tree into a scratch prefix, then configures, builds and runs two tiny
# consumer projects that use find_package(convexstitch): consumer/ (no components, links
# convexstitch::convexstitch) and estimation_consumer/ (COMPONENTS estimation, links
# convexstitch::estimation, with the other modules' packages made unfindable).
add_test(NAME install/find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DESTIMATION_CONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/estimation_consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(install/find_package_consumer PROPERTIES TIMEOUT 600)
