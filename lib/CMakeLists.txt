find_package(CGAL 5.5 REQUIRED)

# core: status codes. Header-mostly, no dependencies.
convexstitch_add_module(NAME core
  SOURCES src/core/status.cc)

# geometry: Eigen in the public headers; CGAL only inside the .cc files.
convexstitch_add_module(NAME geometry
  SOURCES src/geometry/homography.cc
          src/geometry/normalization.cc
          src/geometry/conic.cc
          src/geometry/ellipse_fit.cc
          src/geometry/checks.cc
  PUBLIC_LINK convexstitch::core Eigen3::Eigen
  PRIVATE_LINK CGAL::CGAL)

# estimation: linear solvers, metrics, robust estimators. Eigen only.
convexstitch_add_module(NAME estimation
  SOURCES src/estimation/solvers/linear_system.cc
          src/estimation/solvers/dlt.cc
          src/estimation/solvers/convex_dlt.cc
          src/estimation/metrics.cc
          src/estimation/refine.cc
          src/estimation/guard.cc
          src/estimation/lo_ransac.cc
          src/estimation/gnc.cc
          src/estimation/estimate_homography.cc
  PUBLIC_LINK convexstitch::geometry Eigen3::Eigen)

# Umbrella target.
add_library(convexstitch INTERFACE)
add_library(convexstitch::convexstitch ALIAS convexstitch)
set_target_properties(convexstitch PROPERTIES EXPORT_NAME convexstitch)
target_link_libraries(convexstitch INTERFACE convexstitch::core convexstitch::geometry
                                             convexstitch::estimation)
install(TARGETS convexstitch EXPORT convexstitchTargets)

# Private dependencies that a consumer of the static libraries must also find.
set(CONVEXSTITCH_CONFIG_PRIVATE_DEPS "find_dependency(CGAL)" PARENT_SCOPE)
