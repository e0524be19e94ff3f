# convexstitch::cgal_link_interface: what a program linking the static convexstitch_geometry
# needs because of CGAL -- CGAL's link interface without CGAL itself.
#
# CGAL is header-only (Debian 12's libcgal-dev): the algorithms lib/src/geometry/ellipse_fit.cc
# uses are compiled into libconvexstitch_geometry.a, and all they leave undefined are GMP
# functions (the exact fallback of Epick's filtered predicates; `nm -u` on the archive lists
# __gmpq_*, __gmpn_* and __gmpz_*). CGAL::CGAL's link interface is MPFR, GMP and Threads
# (CGAL_SetupGMP.cmake, CGAL_SetupCGALDependencies.cmake; plus libgmpxx when found, whose few
# out-of-line functions are stream operators that nothing here references), the rest of it
# being include directories (CGAL, Boost) that only the compilation of ellipse_fit.cc uses. So geometry links
# CGAL::CGAL for its build only and exports this target in its place: a consumer of geometry
# (hence of estimation) needs libgmp and libmpfr (libgmp-dev, libmpfr-dev), not CGAL and Boost.
#
# Included by the top CMakeLists.txt (before lib/, so that every directory of the build sees
# the target) and by the installed convexstitchConfig.cmake; the caller has found Threads.
if(NOT TARGET convexstitch::cgal_link_interface)
  find_library(CONVEXSTITCH_GMP_LIBRARY NAMES gmp)
  find_library(CONVEXSTITCH_MPFR_LIBRARY NAMES mpfr)
  if(CONVEXSTITCH_GMP_LIBRARY AND CONVEXSTITCH_MPFR_LIBRARY AND TARGET Threads::Threads)
    add_library(convexstitch::cgal_link_interface INTERFACE IMPORTED)
    # MPFR before GMP: MPFR calls GMP, and static archives resolve left to right.
    set_target_properties(convexstitch::cgal_link_interface PROPERTIES
      INTERFACE_LINK_LIBRARIES
        "${CONVEXSTITCH_MPFR_LIBRARY};${CONVEXSTITCH_GMP_LIBRARY};Threads::Threads")
  endif()
endif()
if(TARGET convexstitch::cgal_link_interface)
  set(convexstitch_cgal_link_interface_FOUND TRUE)
else()
  set(convexstitch_cgal_link_interface_FOUND FALSE)
endif()
