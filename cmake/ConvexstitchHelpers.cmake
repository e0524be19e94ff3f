# Shared compile settings for every convexstitch target.
function(convexstitch_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(CONVEXSTITCH_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(CONVEXSTITCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(CONVEXSTITCH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CONVEXSTITCH_FUZZ needs clang (libFuzzer), e.g. CXX=clang++-14")
  endif()
  if(CONVEXSTITCH_SANITIZE)
    message(FATAL_ERROR "CONVEXSTITCH_FUZZ already enables ASan and UBSan; drop CONVEXSTITCH_SANITIZE")
  endif()
  # Coverage instrumentation for libFuzzer in every object; the fuzz executables add
  # -fsanitize=fuzzer (libFuzzer's main) at link time (tests/fuzz/CMakeLists.txt). UBSan does not
  # recover, so undefined behaviour stops the fuzzer with the input saved.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# In the fuzz build, compiles `target` without the fuzzer's coverage and the sanitizers, and at
# -O0 without debug information: for libraries that a fuzz target only links (fast to compile,
# see tests/fuzz/CMakeLists.txt). Code that calls them stays instrumented; ASan still checks
# their heap blocks through its malloc and free.
function(convexstitch_fuzz_uninstrumented target)
  set_property(TARGET ${target} PROPERTY COMPILE_OPTIONS "")
  target_compile_options(${target} PRIVATE -O0 -g0)
  convexstitch_set_warnings(${target})
endfunction()

# convexstitch_add_module(NAME <module> SOURCES ... PUBLIC_LINK ... PRIVATE_LINK ...)
# Creates convexstitch_<module> with the alias convexstitch::<module>.
function(convexstitch_add_module)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC_LINK;PRIVATE_LINK" ${ARGN})
  set(target convexstitch_${ARG_NAME})
  add_library(${target} ${ARG_SOURCES})
  add_library(convexstitch::${ARG_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARG_NAME})
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_LINK} PRIVATE ${ARG_PRIVATE_LINK})
  convexstitch_set_warnings(${target})
  install(TARGETS ${target} EXPORT convexstitchTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()
