#!/usr/bin/env bash
# Proves a fresh install: a new virtual environment installs the wheel that scripts/setup.sh built
# (dist/), compiling nothing (--only-binary: numpy and tqdm come as wheels too), and runs the
# README's main command with the shipped default config.
set -euo pipefail
cd "$(dirname "$0")/.."
shopt -s nullglob
wheels=(dist/finger_lq-*.whl)
if [[ ${#wheels[@]} -ne 1 ]]; then
  echo "fresh install: expected one wheel in dist/ (run scripts/setup.sh first), found ${#wheels[@]}" >&2
  exit 1
fi
venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --only-binary=:all: "${wheels[0]}"
out="$(mktemp -d)"
"$venv/bin/finger_lq" --config apps/paper.yaml --out "$out" --quiet
"$venv/bin/python" -c "import json, sys; s = json.load(open(sys.argv[1])); assert s['ok'], s; print('fresh install: ok, contact at', s['simulation']['contact_time_s'], 's')" "$out/summary.json"
