# A stand-alone project that uses the installed engine the way a robot controller would.
cmake_minimum_required(VERSION 3.18)
project(finger_lq_consumer LANGUAGES CXX)
find_package(finger_lq CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE finger_lq::finger_lq)
