#!/usr/bin/env bash
# Builds the C++ tests with AddressSanitizer and UndefinedBehaviorSanitizer (Debian's GCC) in their own
# build folder and runs them under ctest. Any report fails the run (halt_on_error, no recovery).
#
# The tests instantiate the engine from the headers (FINGER_LQ_INSTANTIATE=OFF): for the few tests run
# here that is cheaper than compiling the library's every instantiation sanitized (measured: the
# library's instantiation files take 2-4x their release time under ASan). Each sanitized test file is
# expensive to compile (ASan, header-only: test_constrained_lq 1077 s, test_dynamics 637 s,
# test_hybrid_simulator 600 s, test_ilqr > 600 s of one core; all eight took 49 min), so CI runs the
# ones that reach every engine path through the task and every line of the I/O: the chain, the model
# errors, the task end to end (design, iLQR, simulator with impact and contact, n = 3 and run-time n)
# and the task loader and output folder. `scripts/sanitizers.sh --all` builds and runs every test
# (the solver tests' own sizes and oracles, the simulator's unilateral paths, the no-allocation tests).
set -euo pipefail
cd "$(dirname "$0")/.."
# Warnings are shown but not errors here (nor in the fuzz build): GCC's manual recommends against
# combining -Werror with sanitizers, which raise the rate of false -Wmaybe-uninitialized warnings. The
# release build, which CI holds to -Werror, compiles the same code.
# -g1: line tables only, enough for the reports' stack traces (file:line per frame) and much cheaper
# to compile for Eigen-heavy code than full debug information. CMAKE_CXX_FLAGS_DEBUG is emptied so that
# the Debug build type appends nothing after these flags (its -g overrode -g1: run_task_3.cpp took
# 494 s of one core with it, 265 s without).
flags="-O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
cmake -S . -B build/sanitizers -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG= \
  -DFINGER_LQ_BUILD_PYTHON=OFF -DFINGER_LQ_BUILD_BENCHMARKS=OFF -DFINGER_LQ_INSTANTIATE=OFF -DFINGER_LQ_WARNINGS_AS_ERRORS=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
tests=(test_chain test_model_errors test_task test_task_yaml)
if [[ "${1:-}" == "--all" ]]; then
  cmake --build build/sanitizers -j "$(nproc)"
  selection=()
else
  cmake --build build/sanitizers -j "$(nproc)" --target "${tests[@]}"
  selection=(-R "^($(IFS='|'; echo "${tests[*]}"))\$")
fi
ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  ctest --test-dir build/sanitizers --output-on-failure -j "$(nproc)" "${selection[@]}"
