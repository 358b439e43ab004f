cmake_minimum_required(VERSION 3.18)
# The one place the version is written: pyproject.toml and version.hpp read it from here.
project(finger_lq VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FINGER_LQ_BUILD_TESTS "Build the C++ tests (doctest, ctest)" ON)
option(FINGER_LQ_BUILD_CLI "Build the finger_lq command-line program (needs yaml-cpp, CLI11)" ON)
option(FINGER_LQ_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(FINGER_LQ_BUILD_PYTHON "Build the nanobind extension finger_lq._core" OFF)
option(FINGER_LQ_BUILD_FUZZERS "Build the libFuzzer target of the task loader (clang only)" OFF)
# The project's own code is clean under -Wall -Wextra -Wpedantic (Eigen, doctest, nanobind and the
# other dependencies come in as system headers, so their warnings are theirs). CI (CI=true in the
# environment) makes them errors, in the wheel's build and the tests' alike, so that both compile with
# the same flags and share one build folder; a user's build only shows them, so that a newer
# compiler's new warning cannot break an install.
option(FINGER_LQ_WARNINGS_AS_ERRORS "Make the project's warnings errors (default: on under CI=true)" "$ENV{CI}")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra -Wpedantic)
  if(FINGER_LQ_WARNINGS_AS_ERRORS)
    add_compile_options(-Werror)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # GCC 12's flow-sensitive warnings fire inside Eigen's own code once it is inlined into ours,
      # falsely: -Wuse-after-free on the free in Eigen's resize of a dynamic vector, -Warray-bounds on a
      # packet load in the vectorised loop of a 1 x 1 copy (which runs for none of its one element).
      # Shown, not errors.
      add_compile_options(-Wno-error=use-after-free -Wno-error=array-bounds -Wno-error=maybe-uninitialized)
    endif()
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/finger_lq/version.hpp @ONLY)

if(FINGER_LQ_BUILD_FUZZERS)
  # Coverage instrumentation and sanitizers for everything the fuzz target links (the loader too).
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FINGER_LQ_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The engine (headers in cpp/include, compiled once in cpp/src: finger_lq::finger_lq, Eigen only) and
# the front ends' shared task loading and CSV/summary output (finger_lq_io, yaml-cpp).
add_subdirectory(cpp/src)

if(NOT SKBUILD)
  install(TARGETS finger_lq_base finger_lq EXPORT finger_lqTargets COMPONENT dev)
  install(DIRECTORY cpp/include/finger_lq DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
  install(FILES ${PROJECT_BINARY_DIR}/include/finger_lq/version.hpp
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/finger_lq COMPONENT dev)
  set(FINGER_LQ_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/finger_lq)
  install(EXPORT finger_lqTargets NAMESPACE finger_lq:: DESTINATION ${FINGER_LQ_CMAKE_DIR} COMPONENT dev)
  configure_package_config_file(cmake/finger_lqConfig.cmake.in
    ${PROJECT_BINARY_DIR}/finger_lqConfig.cmake INSTALL_DESTINATION ${FINGER_LQ_CMAKE_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/finger_lqConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/finger_lqConfig.cmake ${PROJECT_BINARY_DIR}/finger_lqConfigVersion.cmake
          DESTINATION ${FINGER_LQ_CMAKE_DIR} COMPONENT dev)
endif()

if(FINGER_LQ_BUILD_CLI)
  add_subdirectory(apps)
endif()
if(FINGER_LQ_BUILD_TESTS AND NOT SKBUILD)
  enable_testing()
  add_subdirectory(cpp/tests)
  add_subdirectory(apps/examples)
endif()
if(FINGER_LQ_BUILD_BENCHMARKS AND NOT SKBUILD)
  add_subdirectory(benchmarks)
endif()
if(FINGER_LQ_BUILD_PYTHON OR SKBUILD)
  add_subdirectory(python/bindings)
endif()
if(FINGER_LQ_BUILD_FUZZERS)
  add_subdirectory(cpp/tests/fuzz)
endif()
