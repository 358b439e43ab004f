#!/usr/bin/env bash
# Installs everything finger_lq needs on a fresh Debian machine (run as root) and the Python
# package itself: the wheel is built once, in place (build/release, no isolated build environment),
# into dist/, and installed from there. scripts/test.sh reuses build/release, so the engine is
# compiled once for both; scripts/fresh_install.sh installs the same wheel into a new venv.
# --test also installs the test-only packages.
set -euo pipefail
cd "$(dirname "$0")/.."
export DEBIAN_FRONTEND=noninteractive
test_only=false
[[ "${1:-}" == "--test" ]] && test_only=true
# Eigen: the engine. yaml-cpp, CLI11: the CLI's task loader and arguments. doctest: the C++ tests.
packages=(build-essential cmake ninja-build libeigen3-dev libyaml-cpp-dev libcli11-dev doctest-dev)
# clang + libclang-rt: libFuzzer for scripts/fuzz.sh (GCC has no fuzzer).
if $test_only; then packages+=(clang libclang-rt-14-dev); fi
# apt-get only for what is missing: with every package present, `apt-get update` and the install's
# dependency walk take ~20 s here and change nothing.
installed=$(dpkg-query -W -f='${Status}\n' "${packages[@]}" 2>/dev/null | grep -c '^install ok installed$' || true)
if [[ "$installed" -ne "${#packages[@]}" ]]; then
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
fi
# pip likewise, for what this Python does not satisfy (scripts/missing_requirements.py): each pip call
# costs ~8 s of index round trips even when it installs nothing. pip >= 23.1 passes --config-settings
# to the backend. The build backend and what the build imports (pyproject.toml's build-system) go
# into this Python, so that the wheel builds without an isolated environment and its build folder can
# be reused.
pip_install_missing() {
  local out missing=()
  out=$(python3 scripts/missing_requirements.py "$@")
  [[ -z "$out" ]] || mapfile -t missing <<<"$out"
  if ((${#missing[@]})); then python3 -m pip install -q "${missing[@]}"; fi
}
pip_install_missing "pip>=23.1"
pip_install_missing "scikit-build-core>=0.10" "nanobind>=2.0" "numpy>=1.22"
if $test_only; then pip_install_missing -r requirements-test.txt; fi
rm -rf dist
python3 -m pip wheel -q --no-build-isolation --no-deps -w dist . --config-settings=build-dir=build/release
python3 -m pip uninstall -q -y finger_lq 2>/dev/null || true
python3 -m pip install -q dist/finger_lq-*.whl
