# The engine, compiled once. Its headers (cpp/include) stay usable alone, for any size; these two
# libraries hold what is compiled once: the non-template code and the explicit instantiations for
# n = 3 and Dynamic (with m = Dynamic constraints where the Python bindings need them, and the pinned
# fingertip m = 2 for n = 3; config.hpp),
# which every target that links them uses instead of its own.
#
# finger_lq_base: the task's data (TaskConfig and its validation) and the chain - all that the task
# loader needs, so the loader's fuzz build compiles no solver.
option(FINGER_LQ_INSTANTIATE
  "Compile the engine for n = 3 and Dynamic once, into the library (OFF: every user instantiates it from the headers; the sanitizer build, which runs a few tests, is cheaper that way)"
  ON)
# The non-template checks and settings every front end and engine file uses, compiled once (as inline header
# functions every file compiled their string formatting again).
add_library(finger_lq_base STATIC
  errors.cpp
  task_config.cpp
  model/chain_params.cpp
  sim/sim_settings.cpp
  control/ilqr_settings.cpp
  control/surface_clearance_settings.cpp
  control/landing_speed_settings.cpp)
# finger_lq (finger_lq::finger_lq): the whole engine and run_task. What a C++ controller links.
# Its sources are added below, the instantiation files first: ninja starts ready jobs in the order of its
# manifest, which is the order of a target's sources (a unity group where its first file is), so the longest
# units come first and the short ones fill the cores at the end. Listed the other way round, the actuator group,
# the longest single unit, started only when a core came free (at 180 s of 437 s in a wheel build with another
# build on the machine) and ran alone at the end; on an idle machine the clean-clone setup stage took the same
# time either way (190 s against 192 s), so this matters only when the cores are shared.
add_library(finger_lq STATIC)
add_library(finger_lq::finger_lq ALIAS finger_lq)
foreach(lib finger_lq_base finger_lq)
  target_include_directories(${lib} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/cpp/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${lib} PUBLIC Eigen3::Eigen)
  target_compile_features(${lib} PUBLIC cxx_std_17)
  # One Eigen memory layout for the library and everything that links it. Eigen derives its alignment
  # from the target flags (16 bytes by default, 32 with -mavx or -march=native), and a controller
  # compiled with -mavx then assumed 32-byte alignment of the library's data and freed the library's
  # MatX buffers (glibc's malloc) through its own "handmade" aligned free: a crash when the first
  # TaskConfig or TaskResult was destroyed (the -march=native benchmarks and an -mavx build of the
  # package test showed it). With these two, every side aligns to 16 and allocates with malloc, which
  # is what the library gets on x86-64 glibc without such flags anyway; AVX code then uses unaligned
  # 32-byte loads, which cost the same on current CPUs.
  target_compile_definitions(${lib} PUBLIC EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MALLOC_ALREADY_ALIGNED=1)
endforeach()
if(FINGER_LQ_INSTANTIATE)
  target_sources(finger_lq_base PRIVATE instantiate/chain.cpp)
  # Longest unit first (CPU seconds of a wheel build, GCC 12: actuator ~114, engine_3 ~78, engine_dynamic ~58;
  # then friction_3 ~18 and, below, the decompositions ~54).
  target_sources(finger_lq PRIVATE
    instantiate/actuator_3.cpp
    instantiate/actuator_dynamic.cpp
    instantiate/dynamics_3.cpp
    instantiate/dynamics_dynamic.cpp
    instantiate/ilqr_3.cpp
    instantiate/ilqr_dynamic.cpp
    instantiate/constrained_lq_3.cpp
    instantiate/constrained_lq_dynamic.cpp
    instantiate/simulator_3.cpp
    instantiate/simulator_dynamic.cpp
    instantiate/contact_3_2.cpp
    instantiate/contact_dynamic_dynamic.cpp
    instantiate/simulator_dynamic_dynamic.cpp
    instantiate/friction_3.cpp
    instantiate/friction_dynamic.cpp)
  # Compiled as three translation units, one per size, rather than one per file (CMake's unity build,
  # in groups): an instantiation file compiles the model and the Eigen code it inlines again, so the
  # files of one size repeated most of each other's work. A group compiles it once: GCC 12 took 112 s
  # of one core for the n = 3 group against 174 s file by file, 85 s against 201 s for Dynamic and
  # 94 s against 143 s for the decompositions (BENCHMARKS.md, "Build"). Each file stays its own
  # concept; a group's first file defines FINGER_LQ_INSTANTIATING before config.hpp is read, and the
  # run_task files come after the instantiation files (below) so that no group starts with one.
  set_source_files_properties(
    instantiate/dynamics_3.cpp instantiate/ilqr_3.cpp instantiate/constrained_lq_3.cpp
    instantiate/simulator_3.cpp instantiate/contact_3_2.cpp task/run_task_3.cpp
    PROPERTIES UNITY_GROUP engine_3)
  set_source_files_properties(
    instantiate/dynamics_dynamic.cpp instantiate/ilqr_dynamic.cpp instantiate/constrained_lq_dynamic.cpp
    instantiate/simulator_dynamic.cpp instantiate/contact_dynamic_dynamic.cpp
    instantiate/simulator_dynamic_dynamic.cpp task/run_task_dynamic.cpp
    PROPERTIES UNITY_GROUP engine_dynamic)
  set_source_files_properties(instantiate/friction_3.cpp PROPERTIES UNITY_GROUP friction_3)
  set_source_files_properties(instantiate/friction_dynamic.cpp PROPERTIES UNITY_GROUP friction_dynamic)
  # The actuator lag's models and contact design (issue 18), both sizes in one unit: small, and apart from the
  # paper's groups so that they do not grow.
  set_source_files_properties(instantiate/actuator_3.cpp instantiate/actuator_dynamic.cpp
    PROPERTIES UNITY_GROUP actuator)
  # Everything that links the library uses its instantiations (config.hpp).
  foreach(lib finger_lq_base finger_lq)
    target_compile_definitions(${lib} PUBLIC FINGER_LQ_EXTERN_TEMPLATES=1)
  endforeach()
endif()
# The non-template engine code (the decompositions group, and the zoh's own unit), after the instantiation files.
target_sources(finger_lq PRIVATE
  model/singular_values.cpp
  control/constrained_lq.cpp
  control/constrained_lq_rollout.cpp
  control/delayed_loop.cpp
  control/zoh.cpp
  control/dae_realisation.cpp
  control/relative_degree.cpp
  control/lagged_contact_design.cpp
  task/run_task.cpp)
# After the instantiation files, so that no unity group starts with a run_task file (see above).
# lagged_task_*.cpp (the task with the actuator lag, one unit per size) are in no group: with the extern templates
# they compile only the task's glue, and the paper's groups do not see the lagged engine.
target_sources(finger_lq PRIVATE task/run_task_3.cpp task/run_task_dynamic.cpp task/lagged_task_3.cpp
  task/lagged_task_dynamic.cpp)
# The setup-time decompositions (SVD, LU, eigen-solvers: the realisation, the steady state, the weight checks)
# in one unit, with or without the instantiation files: each file compiles the same Eigen decompositions, and
# the sanitizer build (FINGER_LQ_INSTANTIATE=OFF), where ASan multiplies their cost, compiled them file by file.
set_target_properties(finger_lq PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(
  model/singular_values.cpp control/constrained_lq.cpp control/constrained_lq_rollout.cpp
  control/delayed_loop.cpp control/dae_realisation.cpp control/relative_degree.cpp
  control/lagged_contact_design.cpp task/run_task.cpp
  PROPERTIES UNITY_GROUP decompositions)
target_link_libraries(finger_lq PUBLIC finger_lq_base)

# finger_lq_io: the front ends' shared, non-template code (YAML task files in, CSV/summary out).
# It is the only user of yaml-cpp; the engine itself needs Eigen only.
if(FINGER_LQ_BUILD_CLI OR FINGER_LQ_BUILD_PYTHON OR FINGER_LQ_BUILD_FUZZERS OR SKBUILD)
  find_package(yaml-cpp REQUIRED)
  add_library(finger_lq_io STATIC
    io/describe.cpp
    io/task_yaml.cpp
    io/atomic_file.cpp
    io/output_folder.cpp
    io/task_output.cpp)
  target_include_directories(finger_lq_io PUBLIC ${PROJECT_SOURCE_DIR}/cpp/src)
  # The wheel carries yaml-cpp itself, so that it installs and runs where Debian's libyaml-cpp is
  # absent: its CLI links yaml-cpp's static archive (apps/), its extension the shared library, copied
  # beside it (python/bindings/; Debian's archive is not position-independent enough for a shared
  # object). scripts/fresh_install.sh checks the wheel's ELF files with ldd. Elsewhere the programs
  # link Debian's shared library through finger_lq_io.
  if(SKBUILD)
    target_include_directories(finger_lq_io PRIVATE $<TARGET_PROPERTY:yaml-cpp,INTERFACE_INCLUDE_DIRECTORIES>)
    target_link_libraries(finger_lq_io PUBLIC finger_lq_base)
  else()
    target_link_libraries(finger_lq_io PUBLIC finger_lq_base PRIVATE yaml-cpp)
  endif()
endif()
