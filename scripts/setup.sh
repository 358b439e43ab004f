#!/usr/bin/env bash
# Installs everything finger_lq needs on a fresh Debian machine (run as root) and the Python
# package itself (which builds the C++ engine and the finger_lq CLI through scikit-build-core).
# --test also installs the test-only Python packages.
set -euo pipefail
cd "$(dirname "$0")/.."
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# Eigen: the engine. yaml-cpp, CLI11: the CLI's task loader and arguments. doctest: the C++ tests.
apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build libeigen3-dev libyaml-cpp-dev libcli11-dev doctest-dev >/dev/null
python3 -m pip install -q --upgrade pip
if [[ "${1:-}" == "--test" ]]; then
  # clang + libclang-rt: libFuzzer for scripts/fuzz.sh (GCC has no fuzzer).
  apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev >/dev/null
  python3 -m pip install -q -r requirements-test.txt
fi
python3 -m pip install -q .
