# finger_lq._core: marshalling only, no numerics (one bind_<concept>.cpp per engine concept).
find_package(Python 3.8 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_core NB_STATIC
  module.cpp
  bind_errors.cpp
  bind_model.cpp
  bind_batch.cpp
  bind_sim.cpp
  bind_free_terms.cpp
  bind_ilqr.cpp
  bind_constrained_lq.cpp
  bind_lagged.cpp
  bind_task.cpp)
target_link_libraries(_core PRIVATE finger_lq::finger_lq finger_lq_io)
# One translation unit for the bind files (CMake's unity build): each of them parsed nanobind, Eigen
# and the engine's headers and instantiated nanobind's Eigen casters again. GCC 12: 62 CPU-s for the
# six files of the time against 111 s file by file (BENCHMARKS.md, "Build"). Their helpers live in
# anonymous namespaces, so two files must not give one the same name.
set_target_properties(_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
target_compile_definitions(_core PRIVATE FINGER_LQ_VERSION_INFO="${PROJECT_VERSION}")

if(SKBUILD)
  # The wheel's extension carries yaml-cpp's shared library beside it, found through $ORIGIN
  # (cpp/src/CMakeLists.txt says why).
  find_package(yaml-cpp REQUIRED)
  target_link_libraries(_core PRIVATE yaml-cpp)
  set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN")
  install(FILES $<TARGET_FILE:yaml-cpp> DESTINATION finger_lq RENAME $<TARGET_SONAME_FILE_NAME:yaml-cpp>
          COMPONENT python)
  install(TARGETS _core LIBRARY DESTINATION finger_lq COMPONENT python)
  # Type stubs generated from the compiled module (checked for drift by the tests).
  nanobind_add_stub(_core_stub MODULE _core OUTPUT _core.pyi
    PYTHON_PATH $<TARGET_FILE_DIR:_core> DEPENDS _core MARKER_FILE py.typed)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi ${CMAKE_CURRENT_BINARY_DIR}/py.typed
          DESTINATION finger_lq COMPONENT python)
endif()
