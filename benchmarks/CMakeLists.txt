# Benchmark programs: figures for BENCHMARKS.md (never timed assertions in tests).
foreach(bench bench_model bench_sim bench_ilqr bench_constrained_lq bench_actuator)
  add_executable(${bench} ${bench}.cpp)
  target_link_libraries(${bench} PRIVATE finger_lq::finger_lq)
  target_compile_options(${bench} PRIVATE -march=native)
  # The engine instantiated here, with -march=native, rather than the library's copies (config.hpp).
  target_compile_definitions(${bench} PRIVATE FINGER_LQ_HEADER_ONLY)
endforeach()
