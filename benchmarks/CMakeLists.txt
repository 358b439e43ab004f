# Benchmark programs: figures for BENCHMARKS.md (never timed assertions in tests).
foreach(bench bench_model bench_sim bench_ilqr bench_constrained_lq bench_actuator)
  add_executable(${bench} ${bench}.cpp)
  target_link_libraries(${bench} PRIVATE finger_lq::finger_lq)
  target_compile_options(${bench} PRIVATE -march=native)
  # The engine instantiated here, with -march=native, rather than the library's copies (config.hpp).
  target_compile_definitions(${bench} PRIVATE FINGER_LQ_HEADER_ONLY)
endforeach()

# The free phase's re-plans on the paper's task (issue 15, item 4): the task's own stages (cpp/src/task), linked
# against the library's compiled engine as the CLI runs it (no header-only copy, no -march=native), so that its
# figures are the CLI's.
add_executable(bench_mpc bench_mpc.cpp)
target_link_libraries(bench_mpc PRIVATE finger_lq::finger_lq)
target_include_directories(bench_mpc PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
