find_package(doctest REQUIRED)

# The tests compile at -O1 whatever the build type (the library they link keeps it: -O3 in Release). They check
# numbers, sizes and allocations, not speed, and -O1 takes a fifth less compile time than -O3 on the largest
# (test_constrained_lq: 95 s of one core against 119 s). Their numbers do not depend on it: GCC keeps IEEE
# semantics at every level (no reassociation without -ffast-math, no FMA contraction without -mfma on x86-64),
# and Eigen chooses its vectorised kernels by template, not by optimisation level. Later -O options win.
add_compile_options(-O1)

add_library(finger_lq_test_main OBJECT test_main.cpp)
target_link_libraries(finger_lq_test_main PUBLIC doctest::doctest)

# The shared fixtures (the paper's finger, surface, postures and test torque laws), compiled once for
# every test that uses them.
add_library(finger_lq_test_support STATIC support/paper_fixtures.cpp)
target_link_libraries(finger_lq_test_support PUBLIC finger_lq::finger_lq)
target_include_directories(finger_lq_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The contact design's three reference problems, designed in their own file so that their sizes
# (m = 2, n = 4) compile beside test_constrained_lq.cpp rather than inside it (together they took
# 356 s of one core, the test build's second-longest pole).
add_library(finger_lq_contact_designs STATIC support/contact_designs.cpp)
target_link_libraries(finger_lq_contact_designs PUBLIC finger_lq_test_support doctest::doctest)
# The dense least-squares oracle of Theorem 2 (the contact design's and the lagged design's tests), compiled
# once: as a header it compiled in both tests and again for each design type they name.
add_library(finger_lq_dense_oracle STATIC support/dense_lq_oracle.cpp)
target_link_libraries(finger_lq_dense_oracle PUBLIC finger_lq::finger_lq doctest::doctest)
target_include_directories(finger_lq_dense_oracle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# The counting allocator (replaces malloc and operator new): only for the executables that count
# allocations (test_no_malloc, the embedding example). An object library, so that its definitions are
# linked whether or not a symbol pulls them in.
add_library(finger_lq_allocation_counter OBJECT support/allocation_counter.cpp)
target_include_directories(finger_lq_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# One executable per test file, registered with ctest under its own name.
function(finger_lq_add_test name)
  add_executable(${name} ${name}.cpp $<TARGET_OBJECTS:finger_lq_test_main>)
  target_link_libraries(${name} PRIVATE finger_lq::finger_lq finger_lq_test_support doctest::doctest ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME ${name} COMMAND ${name})
endfunction()

# The longest compiles first: ninja starts ready jobs in the order of its manifest, which is the order of the
# targets here, so a long file listed last ran alone at the end (test_ilqr, ~46 CPU-s, started at 263 s of a 377 s
# test build at load ~5; on an idle machine the clean-clone tests stage took about the same either way). CPU seconds of one core at -O1 (GCC 12): test_ilqr 46, test_no_malloc_ilqr 43,
# test_no_malloc_long_chain 41, test_dynamics 33, test_lagged_ilqr 32, test_constrained_lq 26; the rest under 20.
# Free-motion iLQR (Theorem 1).
finger_lq_add_test(test_ilqr)
# The real-time paths (model calls, the constrained LQ controller, the simulator's step loop, an
# iLQR re-solve and its policy) make no heap allocation: counted by the replaced malloc, in the
# library's own compiled code. Three files, so that the sizes they instantiate (n = 6, 12) compile
# side by side: as one file it was the test build's longest pole (448 s of one core).
finger_lq_add_test(test_no_malloc_ilqr finger_lq_allocation_counter)
finger_lq_add_test(test_no_malloc_long_chain finger_lq_allocation_counter)
# The run-time-sized (Dynamic) engine's model calls, iLQR re-solve and simulator steps, in the library's
# compiled Dynamic code, and their results against the fixed-size engine's (issue 17, item 1).
finger_lq_add_test(test_no_malloc_dynamic finger_lq_allocation_counter)
finger_lq_add_test(test_no_malloc finger_lq_allocation_counter)
finger_lq_add_test(test_dynamics)
finger_lq_add_test(test_lagged_ilqr finger_lq_allocation_counter)
finger_lq_add_test(test_constrained_lq finger_lq_contact_designs finger_lq_dense_oracle)
finger_lq_add_test(test_ilqr_end_game)
# Longer chains (n = 6, 12; run-time sized, so the library's compiled engine: no fixed-size engine to compile).
finger_lq_add_test(test_ilqr_long_chain)
finger_lq_add_test(test_chain)
finger_lq_add_test(test_model_errors)
finger_lq_add_test(test_actuator finger_lq_allocation_counter finger_lq_dense_oracle)

# The hybrid simulator.
finger_lq_add_test(test_hybrid_simulator)
# A transport delay on the command: the FIFO policy and the delayed loop (issue 18).
finger_lq_add_test(test_delay finger_lq_contact_designs finger_lq_allocation_counter)

# The point contact with friction: stick, slip, re-stick, lift-off (and no allocation in a step).
finger_lq_add_test(test_friction finger_lq_allocation_counter)

# The free-phase surface-clearance penalty and the iLQR with a running penalty.
finger_lq_add_test(test_surface_clearance)
# The tapping task end to end (run_task).
finger_lq_add_test(test_task)
# Contact sensing and the soft landing (issue 15).
finger_lq_add_test(test_sensing)
# The discretisations (Euler, exact ZOH) and the contact design's reduced continuous model.
finger_lq_add_test(test_zoh)
# Designs for any finger: the finger-scaled weights, fingers of other sizes on the paper's task.
finger_lq_add_test(test_fingers)
# Receding-horizon re-planning of the free phase (issue 15, item 4): the iLQR's tail re-solve, no allocation in it,
# and the task's re-planning law (run_task_fixed for both sizes: the task's own headers, cpp/src).
finger_lq_add_test(test_mpc finger_lq_allocation_counter)
target_include_directories(test_mpc PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)

# An outside C++ project finds the installed package and links finger_lq::finger_lq.
add_test(NAME test_install_consumer
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer -DGENERATOR=${CMAKE_GENERATOR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)

# The task layer (YAML loader, task run, CSV/summary output) lives in finger_lq_io.
if(TARGET finger_lq_io)
  finger_lq_add_test(test_task_yaml finger_lq_io)
  target_compile_definitions(test_task_yaml PRIVATE FINGER_LQ_APPS_DIR="${PROJECT_SOURCE_DIR}/apps")
endif()
