# The embedding example: the paper's controllers designed once, then an allocation-free 1 kHz loop.
# Built and run by ctest (its exit status says whether the tap succeeded).
add_executable(control_loop control_loop.cpp)
target_link_libraries(control_loop PRIVATE finger_lq::finger_lq)
# The loop runs with Eigen's allocation check armed.
target_compile_definitions(control_loop PRIVATE EIGEN_RUNTIME_NO_MALLOC)
add_test(NAME control_loop COMMAND control_loop)
