#!/usr/bin/env bash
# Builds the like-for-like Crocoddyl comparison (issue 16) into build/peer/ (from the repository root):
#   build/peer/bench_ilqr-generic   bench_ilqr.cpp, g++ -O3 -DNDEBUG (the headline: the wheels are generic)
#   build/peer/bench_ilqr-native    the same with -march=native (beside it)
#   build/peer/croc_explicit_euler   Crocoddyl's SolverDDP on the same problem (-O3 -DNDEBUG)
# VENV: a Python environment with crocoddyl (PyPI, 3.2.1) and pin; default /work/venv-ilqr.
# Not part of .ci/run or scripts/test.sh. Then: python benchmarks/compare_ilqr.py --peer build/peer
set -euo pipefail
VENV=${VENV:-/work/venv-ilqr}
mkdir -p build/peer
# Only --peer and --peer-check (BENCH_ILQR_PEER_ONLY): the n = 12 tables would make the compile 4x longer.
common=(-std=c++17 -O3 -DNDEBUG -DFINGER_LQ_HEADER_ONLY -DBENCH_ILQR_PEER_ONLY -Icpp/include -I/usr/include/eigen3)
srcs=(benchmarks/bench_ilqr.cpp cpp/src/control/ilqr_settings.cpp cpp/src/errors.cpp cpp/src/model/chain_params.cpp)
g++ "${common[@]}" "${srcs[@]}" -o build/peer/bench_ilqr-generic
g++ "${common[@]}" -march=native "${srcs[@]}" -o build/peer/bench_ilqr-native
# Crocoddyl's wheel and pin's may sit in different site-packages: every cmeel prefix the environment sees.
# (Compiled directly: pin's CMake config wants urdfdom_headers, which the wheels do not ship.) The
# definitions are those of the crocoddyl::crocoddyl and pinocchio::pinocchio CMake targets.
mapfile -t prefixes < <("$VENV/bin/python" - <<'PY'
import os, site, sys
paths = site.getsitepackages() + [p for p in sys.path if p.endswith("site-packages")]
for p in dict.fromkeys(os.path.join(p, "cmeel.prefix") for p in paths):
    if os.path.isdir(p):
        print(p)
PY
)
inc=() lib=()
for p in "${prefixes[@]}"; do
  inc+=(-I"$p/include")
  [ -d "$p/include/pinocchio/deprecated" ] && inc+=(-I"$p/include/pinocchio/deprecated")  # pin 4's old paths
  lib+=(-L"$p/lib" -Wl,-rpath,"$p/lib")
done
g++ -std=c++17 -O3 -DNDEBUG -Wno-deprecated-declarations -DPINOCCHIO_ENABLE_COMPATIBILITY_WITH_VERSION_2 -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 "${inc[@]}" -I/usr/include/eigen3 -c benchmarks/peer/croc_explicit_euler.cpp \
  -o build/peer/croc_explicit_euler.o
# DT_RPATH (not RUNPATH), so that libcrocoddyl finds pin's libraries in the other prefix too.
g++ build/peer/croc_explicit_euler.o -o build/peer/croc_explicit_euler -Wl,--disable-new-dtags "${lib[@]}" \
  -lcrocoddyl -lpinocchio_default -lboost_filesystem -lboost_serialization -fopenmp
