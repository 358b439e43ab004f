#!/usr/bin/env bash
# Builds the C++ tests with AddressSanitizer and UndefinedBehaviorSanitizer (Debian's GCC) in their own
# build folder and runs them under ctest. Any report fails the run (halt_on_error, no recovery).
#
# The library is compiled sanitized once, with its instantiations, and the tests use them: the code
# checked is the code that ships. CI runs the tests that cover every engine path once: the model
# (chain, dynamics, model errors), the constrained LQ, the simulator, the iLQR, the task end to end
# and the task loader. Left out: test_no_malloc (the allocation-free paths again; under ASan, which
# owns malloc, it could count operator new only), the clearance-penalty test (its penalty also runs
# in test_task), the control-loop example and the install consumer (a CMake script).
# `scripts/sanitizers.sh --all` builds and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
# -g1: line tables only, enough for the reports' stack traces (file:line per frame) and much cheaper
# to compile for Eigen-heavy code than full debug information.
flags="-O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
cmake -S . -B build/sanitizers -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  -DFINGER_LQ_BUILD_PYTHON=OFF -DFINGER_LQ_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
tests=(test_chain test_dynamics test_model_errors test_constrained_lq test_hybrid_simulator test_ilqr test_task test_task_yaml)
if [[ "${1:-}" == "--all" ]]; then
  cmake --build build/sanitizers -j "$(nproc)"
  selection=()
else
  cmake --build build/sanitizers -j "$(nproc)" --target "${tests[@]}"
  selection=(-R "^($(IFS='|'; echo "${tests[*]}"))\$")
fi
ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  ctest --test-dir build/sanitizers --output-on-failure -j "$(nproc)" "${selection[@]}"
