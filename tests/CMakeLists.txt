find_package(GTest REQUIRED)
include(GoogleTest)

# Test support: synthetic scenes with known ground truth.
add_library(convexstitch_test_support STATIC support/synthetic_scene.cc)
target_include_directories(convexstitch_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(convexstitch_test_support PUBLIC convexstitch::convexstitch)
convexstitch_set_warnings(convexstitch_test_support)

# convexstitch_add_test(NAME <module>_<name> SOURCES ... LINK ...)
# One CTest test per GoogleTest case, named <module>/<Suite>.<Case>.
function(convexstitch_add_test)
  cmake_parse_arguments(ARG "" "NAME;MODULE" "SOURCES;LINK" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE convexstitch_test_support GTest::gtest_main
                                            ${ARG_LINK})
  target_compile_definitions(${ARG_NAME} PRIVATE
    CONVEXSTITCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CONVEXSTITCH_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  convexstitch_set_warnings(${ARG_NAME})
  gtest_discover_tests(${ARG_NAME} TEST_PREFIX "${ARG_MODULE}/" DISCOVERY_TIMEOUT 60)
endfunction()

convexstitch_add_test(NAME geometry_homography_test MODULE geometry
  SOURCES geometry/homography_test.cc)
convexstitch_add_test(NAME geometry_ellipse_fit_test MODULE geometry
  SOURCES geometry/ellipse_fit_test.cc)
convexstitch_add_test(NAME estimation_rng_test MODULE estimation
  SOURCES estimation/rng_test.cc)
convexstitch_add_test(NAME estimation_solvers_test MODULE estimation
  SOURCES estimation/dlt_test.cc estimation/convex_dlt_test.cc)
convexstitch_add_test(NAME estimation_metrics_test MODULE estimation
  SOURCES estimation/metrics_test.cc)
convexstitch_add_test(NAME estimation_refine_test MODULE estimation
  SOURCES estimation/refine_test.cc)
convexstitch_add_test(NAME estimation_guard_test MODULE estimation
  SOURCES estimation/guard_test.cc)
convexstitch_add_test(NAME estimation_lo_ransac_test MODULE estimation
  SOURCES estimation/lo_ransac_test.cc)
convexstitch_add_test(NAME estimation_gnc_test MODULE estimation
  SOURCES estimation/gnc_test.cc)
convexstitch_add_test(NAME estimation_estimate_homography_test MODULE estimation
  SOURCES estimation/estimate_homography_test.cc)
target_include_directories(estimation_refine_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)

if(CONVEXSTITCH_BUILD_APP)
  add_subdirectory(app)
endif()
add_subdirectory(install)
