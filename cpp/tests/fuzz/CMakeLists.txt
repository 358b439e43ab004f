# libFuzzer target of the task loader; scripts/fuzz.sh builds it with clang in build/fuzz and runs it.
# The top-level CMakeLists adds the coverage and sanitizer flags to everything it links.
add_executable(fuzz_task_yaml fuzz_task_yaml.cpp)
target_link_options(fuzz_task_yaml PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_task_yaml PRIVATE finger_lq_io)
