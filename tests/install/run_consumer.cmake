# Driven by the install/find_package_consumer test (see CMakeLists.txt next to this file):
# installs the build tree into a scratch prefix, then configures, builds and runs each consumer.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
# consume(<name> <source dir> <executable> [cmake -D arguments...])
function(consume name source executable)
  run(${CMAKE_COMMAND} -S ${source} -B ${WORK_DIR}/${name} -G ${GENERATOR}
      -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release ${ARGN})
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/${name})
  run(${WORK_DIR}/${name}/${executable})
  message(STATUS "${name} built against ${prefix} and ran successfully")
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
# Everything (no components): convexstitch::convexstitch and the umbrella header.
consume(full ${CONSUMER_SOURCE} consumer)
# The estimation component alone: it needs Eigen and GMP/MPFR, and must not look for the other
# modules' packages (nor CGAL, which the geometry library carries compiled in), so finding
# them is disabled.
consume(estimation ${ESTIMATION_CONSUMER_SOURCE} estimation_consumer
        -DCMAKE_DISABLE_FIND_PACKAGE_CGAL=ON -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON
        -DCMAKE_DISABLE_FIND_PACKAGE_OpenImageIO=ON -DCMAKE_DISABLE_FIND_PACKAGE_Ceres=ON)
