# Benchmark programs: figures for BENCHMARKS.md (never timed assertions in tests).
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE finger_lq::finger_lq)
target_compile_options(bench_model PRIVATE -march=native)
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE finger_lq::finger_lq)
target_compile_options(bench_sim PRIVATE -march=native)
