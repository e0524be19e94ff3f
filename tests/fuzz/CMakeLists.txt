# Fuzz targets (README.md here). Each target is one source file defining LLVMFuzzerTestOneInput,
# built two ways:
#   CONVEXSTITCH_FUZZ=ON (clang, scripts/fuzz.sh): fuzz_<name>, a libFuzzer executable;
#   otherwise: fuzz_<name>_replay (replay_main.cc), the ctest test fuzz/<name>_replay that runs
#   the target once on every file of corpus/<name> and regressions/<name>, so the seeds and the
#   saved crashes are checked by every ctest, the sanitizer build's included.

# convexstitch_add_fuzz_target(NAME <name> SOURCES ... LINK ... INCLUDE ...)
function(convexstitch_add_fuzz_target)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LINK;INCLUDE" ${ARGN})
  if(CONVEXSTITCH_FUZZ)
    set(target fuzz_${ARG_NAME})
    add_executable(${target} ${ARG_SOURCES})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    set(target fuzz_${ARG_NAME}_replay)
    add_executable(${target} ${ARG_SOURCES} replay_main.cc)
    add_test(NAME fuzz/${ARG_NAME}_replay
             COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${ARG_NAME}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${ARG_NAME})
  endif()
  target_link_libraries(${target} PRIVATE ${ARG_LINK})
  if(ARG_INCLUDE)
    target_include_directories(${target} PRIVATE ${ARG_INCLUDE})
  endif()
  convexstitch_set_warnings(${target})
endfunction()

# The CLI's parser is compiled in directly: it needs only the core and geometry headers (Points2
# is an Eigen type), and the app is not built in the fuzz or the sanitizer build.
convexstitch_add_fuzz_target(NAME correspondences
  SOURCES correspondences_fuzzer.cc ${PROJECT_SOURCE_DIR}/app/correspondences.cc
  LINK convexstitch::core Eigen3::Eigen
  INCLUDE ${PROJECT_SOURCE_DIR}/app)

convexstitch_add_fuzz_target(NAME image_load
  SOURCES image_load_fuzzer.cc
  LINK convexstitch::io)

# The project-file reader (app/project_json.cc and the solver names of app/cli_util.cc, compiled
# in). It needs every library for their enum names and StitchOptions::Validate(), so the fuzz
# build compiles geometry, estimation, features and stitching too, but uninstrumented, at -O0
# and without debug information (lib/CMakeLists.txt, convexstitch_fuzz_uninstrumented): the
# parsing and the checks of the project are in project_json.cc, which keeps the coverage and the
# sanitizers; the libraries only name enums and compare numbers for it. Measured on 2 idle cores
# (clean build-fuzz/, scripts/fuzz.sh): MEASURE_UNINSTRUMENTED for this target on top of the
# others, against MEASURE_INSTRUMENTED with the libraries instrumented like core and io (CGAL,
# Ceres and OpenCV headers under ASan at -O2 -g). Splitting the option checks out of the
# libraries would spread the options' validation over two places in each module.
if(CONVEXSTITCH_FUZZ OR CONVEXSTITCH_BUILD_APP)
  find_package(nlohmann_json 3.10 REQUIRED)
  convexstitch_add_fuzz_target(NAME project
    SOURCES project_fuzzer.cc ${PROJECT_SOURCE_DIR}/app/project_json.cc
            ${PROJECT_SOURCE_DIR}/app/cli_util.cc
    LINK convexstitch::convexstitch nlohmann_json::nlohmann_json
    INCLUDE ${PROJECT_SOURCE_DIR}/app)
endif()
