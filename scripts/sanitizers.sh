#!/usr/bin/env bash
# Builds the C++ tests with AddressSanitizer and UndefinedBehaviorSanitizer (Debian's clang 14, whose
# runtimes libclang-rt-14-dev carries; scripts/setup.sh --test installs both) in their own build folder
# and runs them under ctest. Any report fails the run (halt_on_error, no recovery).
#
# clang rather than GCC: the same sanitizers (both compilers take them from LLVM's compiler-rt), at a
# lower compile cost. Measured on this machine: run_task_dynamic.cpp under ASan + UBSan at -O1, GCC 12
# 90 CPU-s and clang 50 (with other builds running); on a clean clone, machine idle, this stage took
# 310 s with GCC and CI's former four tests, 347 s with clang and the nine below. The release build,
# which CI holds to -Werror, stays on GCC.
#
# The tests instantiate the engine from the headers (FINGER_LQ_INSTANTIATE=OFF): for the few tests run
# here that is cheaper than compiling the library's every instantiation sanitized (measured: the
# library's instantiation files take 2-4x their release time under ASan). Each sanitized test file is
# expensive to compile, so CI runs the ones that reach every engine path through the task and every line
# of the I/O: the chain, the model errors, the task end to end (design, iLQR, simulator with impact and
# contact, n = 3 and run-time n), the task loader and output folder; and, since clang made room for them
# (~200 CPU-s more compile under clang, ~30 s more run at -j2), the simulator's unilateral paths (lift-off,
# re-contact), the friction contact, the touchdown sensing, other fingers, and the actuator lag with its dense oracle.
# `scripts/sanitizers.sh --all` builds and runs every test (the solver tests' own sizes and oracles, the
# command delay, the no-allocation tests).
set -euo pipefail
cd "$(dirname "$0")/.."
# Warnings are shown but not errors here (nor in the fuzz build): sanitizers raise the rate of false
# warnings (GCC's manual recommends against -Werror with them), and clang's warning set differs from the
# release build's. The release build, which CI holds to -Werror, compiles the same code.
# -g1: line tables only, enough for the reports' stack traces (file:line per frame) and much cheaper
# to compile for Eigen-heavy code than full debug information. CMAKE_CXX_FLAGS_DEBUG is emptied so that
# the Debug build type appends nothing after these flags (with GCC its -g overrode -g1: run_task_3.cpp
# took 494 s of one core with it, 265 s without).
flags="-O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
cmake -S . -B build/sanitizers -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG= \
  -DFINGER_LQ_BUILD_PYTHON=OFF -DFINGER_LQ_BUILD_BENCHMARKS=OFF -DFINGER_LQ_INSTANTIATE=OFF -DFINGER_LQ_WARNINGS_AS_ERRORS=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
tests=(test_chain test_model_errors test_task test_task_yaml test_hybrid_simulator test_friction test_sensing
  test_fingers test_actuator)
if [[ "${1:-}" == "--all" ]]; then
  cmake --build build/sanitizers -j "$(nproc)"
  selection=()
else
  cmake --build build/sanitizers -j "$(nproc)" --target "${tests[@]}"
  selection=(-R "^($(IFS='|'; echo "${tests[*]}"))\$")
fi
ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  ctest --test-dir build/sanitizers --output-on-failure -j "$(nproc)" "${selection[@]}"
