find_package(CLI11 REQUIRED)
add_executable(finger_lq_cli main.cpp plot_subprocess.cpp)
set_target_properties(finger_lq_cli PROPERTIES OUTPUT_NAME finger_lq)
target_link_libraries(finger_lq_cli PRIVATE finger_lq_io finger_lq::finger_lq CLI11::CLI11)
if(SKBUILD)  # the wheel's CLI carries yaml-cpp (cpp/src/CMakeLists.txt)
  find_library(FINGER_LQ_YAML_CPP_ARCHIVE NAMES libyaml-cpp.a REQUIRED)
  target_link_libraries(finger_lq_cli PRIVATE ${FINGER_LQ_YAML_CPP_ARCHIVE})
endif()
# The CLI is a short process (~25 ms for the paper's task), and loading and relocating libstdc++ and
# yaml-cpp as shared libraries took ~1 ms of its CPU time (BENCHMARKS.md, "The CLI's process"). It links
# both statically where it can: GCC or Clang, yaml-cpp's archive present, no sanitizer (their runtimes
# want the shared C++ library). The shared yaml-cpp that finger_lq_io brings then goes unused and
# --as-needed leaves it out.
option(FINGER_LQ_STATIC_CLI_RUNTIME "Link the CLI's C++ runtime and yaml-cpp statically" ON)
if(FINGER_LQ_STATIC_CLI_RUNTIME AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang"
   AND NOT CMAKE_CXX_FLAGS MATCHES "sanitize" AND NOT CMAKE_EXE_LINKER_FLAGS MATCHES "sanitize")
  if(NOT SKBUILD)
    find_library(FINGER_LQ_YAML_CPP_ARCHIVE NAMES libyaml-cpp.a)
    if(FINGER_LQ_YAML_CPP_ARCHIVE)
      target_link_libraries(finger_lq_cli PRIVATE ${FINGER_LQ_YAML_CPP_ARCHIVE})
      target_link_options(finger_lq_cli PRIVATE -Wl,--as-needed)
    endif()
  endif()
  # Only with yaml-cpp linked in: a shared yaml-cpp would load the shared libstdc++ beside the static one.
  if(FINGER_LQ_YAML_CPP_ARCHIVE)
    target_link_options(finger_lq_cli PRIVATE -static-libstdc++ -static-libgcc)
  endif()
endif()
if(SKBUILD)
  # The wheel puts the CLI on PATH next to python.
  install(TARGETS finger_lq_cli RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR} COMPONENT python)
else()
  install(TARGETS finger_lq_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
endif()
