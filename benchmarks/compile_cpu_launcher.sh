#!/usr/bin/env bash
# A compiler launcher that logs the CPU seconds (user + system) of each compile, so that compile cost is
# measured in the same unit on a busy machine as on an idle one (wall times per file at -j2 count the
# other job too). Use it as CMake's launcher and sum the log (BENCHMARKS.md, "Build"):
#
#   export COMPILE_CPU_LOG=/tmp/cpu.log; rm -f $COMPILE_CPU_LOG
#   cmake -S . -B /tmp/b -G Ninja -DCMAKE_BUILD_TYPE=Release -DFINGER_LQ_BUILD_PYTHON=ON \
#     -DFINGER_LQ_BUILD_TESTS=OFF -DFINGER_LQ_BUILD_BENCHMARKS=OFF -Dnanobind_DIR="$(python3 -m nanobind --cmake_dir)" \
#     -DCMAKE_CXX_COMPILER_LAUNCHER="$PWD/benchmarks/compile_cpu_launcher.sh"
#   ninja -C /tmp/b && awk '{s += $1 + $2} END {print s " CPU-s"}' $COMPILE_CPU_LOG
#
# Each log line: user seconds, system seconds, the object file.
set -euo pipefail
out=""
prev=""
for arg in "$@"; do
  [[ $prev == -o ]] && out=$arg
  prev=$arg
done
exec /usr/bin/time -f "%U %S $out" -a -o "${COMPILE_CPU_LOG:?set COMPILE_CPU_LOG to the log file}" "$@"
