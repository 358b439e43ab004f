#!/usr/bin/env bash
# Fuzzes the task loader (YAML -> TaskConfig -> validation) with libFuzzer under ASan + UBSan.
#   scripts/fuzz.sh [SECONDS]   (default 60; CI runs it bounded like this)
# Needs Debian's clang and libclang-rt (scripts/setup.sh --test installs them). The committed seed corpus
# cpp/tests/fuzz/corpus is read, never written: new inputs go to build/fuzz/corpus, findings to
# build/fuzz/findings (crash-*, timeout-*). Any finding fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DFINGER_LQ_BUILD_FUZZERS=ON -DFINGER_LQ_BUILD_TESTS=OFF -DFINGER_LQ_BUILD_CLI=OFF \
  -DFINGER_LQ_BUILD_BENCHMARKS=OFF -DFINGER_LQ_BUILD_PYTHON=OFF -DFINGER_LQ_WARNINGS_AS_ERRORS=OFF >/dev/null
cmake --build build/fuzz --target fuzz_task_yaml
mkdir -p build/fuzz/corpus build/fuzz/findings
# -timeout: an input taking over 5 s is a hang; -rss_limit_mb: a memory blow-up is a finding too.
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  build/fuzz/cpp/tests/fuzz/fuzz_task_yaml -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -max_len=4096 \
  -dict=cpp/tests/fuzz/task.dict -artifact_prefix=build/fuzz/findings/ -print_final_stats=1 \
  build/fuzz/corpus cpp/tests/fuzz/corpus 2>&1 | tee build/fuzz/last_run.log | grep -E "^(#[0-9]+ +(INITED|DONE)|stat::|==[0-9]+== ?ERROR|SUMMARY|Done)" || true
if compgen -G "build/fuzz/findings/*" >/dev/null; then
  # libFuzzer's report (the stack, then the input as bytes, C-escaped text and Base64): a CI log alone
  # is enough to reproduce the finding.
  sed -n '/ERROR: libFuzzer\|==[0-9]*==ERROR\|^terminate called\|runtime error/,$p' build/fuzz/last_run.log | head -80 >&2
  echo "fuzz: findings in build/fuzz/findings (log: build/fuzz/last_run.log)" >&2
  exit 1
fi
grep -q "^Done [0-9]* runs" build/fuzz/last_run.log || { echo "fuzz: the fuzzer did not finish (log: build/fuzz/last_run.log)" >&2; exit 1; }
echo "fuzz: $(grep -o '^Done [0-9]* runs in [0-9]* second(s)' build/fuzz/last_run.log); corpus $(ls cpp/tests/fuzz/corpus | wc -l) seeds + $(ls build/fuzz/corpus | wc -l) found"
