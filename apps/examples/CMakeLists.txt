# C++ examples of a program that embeds the engine (header-only: finger_lq::finger_lq and Eigen).
# Each example is also a test.
add_executable(control_loop control_loop.cpp)
target_link_libraries(control_loop PRIVATE finger_lq::finger_lq)
# The loop arms Eigen's allocation check: an allocation inside it aborts the example.
target_compile_definitions(control_loop PRIVATE EIGEN_RUNTIME_NO_MALLOC)
if(FINGER_LQ_BUILD_TESTS)
  add_test(NAME example_control_loop COMMAND control_loop)
endif()
