# A stand-alone project that uses the installed engine the way a robot controller would.
cmake_minimum_required(VERSION 3.18)
project(finger_lq_consumer LANGUAGES CXX)
find_package(finger_lq CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE finger_lq::finger_lq)
# Robot controllers are often built with -march=native while the installed library is not; the two must
# agree on Eigen's memory layout (cpp/src/CMakeLists.txt says how). Where this CPU has AVX the consumer is
# built with it, as such a controller would be (without that agreement it crashed freeing a TaskConfig).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND EXISTS /proc/cpuinfo)
  file(READ /proc/cpuinfo cpuinfo)
  if(cpuinfo MATCHES "[ \t]avx[ \t\n]")
    target_compile_options(consumer PRIVATE -mavx)
    message(STATUS "consumer: built with -mavx")
  endif()
endif()
