#!/usr/bin/env bash
# Runs every test: the C++ suite under ctest, then the Python suite under pytest (against the
# installed package: run scripts/setup.sh --test first). The C++ tests build in build/release, the
# wheel's build folder, so the engine library and the CLI that setup.sh compiled are reused.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DSKBUILD=OFF -DFINGER_LQ_BUILD_PYTHON=OFF \
  -DFINGER_LQ_BUILD_TESTS=ON -DFINGER_LQ_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/release -j "$(nproc)"
ctest --test-dir build/release --output-on-failure -j "$(nproc)"
python3 -m pytest -q python/tests
