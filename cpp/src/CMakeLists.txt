# finger_lq_io: the front ends' shared, non-template code (YAML task files in, CSV/summary out).
# It is the only user of yaml-cpp; the engine itself needs Eigen only.
if(FINGER_LQ_BUILD_CLI OR FINGER_LQ_BUILD_PYTHON OR FINGER_LQ_BUILD_FUZZERS OR SKBUILD)
  find_package(yaml-cpp REQUIRED)
  add_library(finger_lq_io STATIC
    io/describe.cpp
    io/task_yaml.cpp
    io/atomic_file.cpp
    io/task_output.cpp)
  target_include_directories(finger_lq_io PUBLIC ${PROJECT_SOURCE_DIR}/cpp/src)
  target_link_libraries(finger_lq_io PUBLIC finger_lq::finger_lq PRIVATE yaml-cpp)
endif()
