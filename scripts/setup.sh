#!/usr/bin/env bash
# Installs everything finger_lq needs on a fresh Debian machine (run as root) and the Python
# package itself: the wheel is built once, in place (build/release, no isolated build environment),
# into dist/, and installed from there. scripts/test.sh reuses build/release, so the engine is
# compiled once for both; scripts/fresh_install.sh installs the same wheel into a new venv.
# --test also installs the test-only packages.
set -euo pipefail
cd "$(dirname "$0")/.."
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# Eigen: the engine. yaml-cpp, CLI11: the CLI's task loader and arguments. doctest: the C++ tests.
apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build libeigen3-dev libyaml-cpp-dev libcli11-dev doctest-dev >/dev/null
python3 -m pip install -q --upgrade pip
# The build backend and what the build imports (pyproject.toml's build-system), in this Python, so
# that the wheel builds without an isolated environment and its build folder can be reused.
python3 -m pip install -q "scikit-build-core>=0.10" "nanobind>=2.0" "numpy>=1.22"
if [[ "${1:-}" == "--test" ]]; then
  # clang + libclang-rt: libFuzzer for scripts/fuzz.sh (GCC has no fuzzer).
  apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev >/dev/null
  python3 -m pip install -q -r requirements-test.txt
fi
rm -rf dist
python3 -m pip wheel -q --no-build-isolation --no-deps -w dist . --config-settings=build-dir=build/release
python3 -m pip uninstall -q -y finger_lq 2>/dev/null || true
python3 -m pip install -q dist/finger_lq-*.whl
