# The embedding example: the paper's controllers designed once, then an allocation-free 1 kHz loop.
# Built and run by ctest (its exit status says whether the tap succeeded).
add_executable(control_loop control_loop.cpp)
# The counting allocator of the tests' support code: the example reports (and fails on) any heap
# allocation made inside its loop, by the engine's compiled code or its own.
target_link_libraries(control_loop PRIVATE finger_lq::finger_lq finger_lq_allocation_counter)
add_test(NAME control_loop COMMAND control_loop)
