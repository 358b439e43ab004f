#!/usr/bin/env bash
# Runs every test: the C++ suite under ctest, then the Python suite under pytest (against the
# installed package: run scripts/setup.sh --test first).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/ctest -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/ctest -j "$(nproc)"
ctest --test-dir build/ctest --output-on-failure -j "$(nproc)"
python3 -m pytest -q python/tests
