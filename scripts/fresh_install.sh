#!/usr/bin/env bash
# Proves a fresh install: a new virtual environment installs the package from this checkout (pip, build
# isolation, nothing preinstalled) and runs the README's main command with the shipped default config.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
# its own build folder: nothing from the development build is reused
"$venv/bin/python" -m pip install -q . --config-settings=build-dir=build/fresh_install
out="$(mktemp -d)"
"$venv/bin/finger_lq" --config apps/paper.yaml --out "$out" --quiet
"$venv/bin/python" -c "import json, sys; s = json.load(open(sys.argv[1])); assert s['ok'], s; print('fresh install: ok, contact at', s['simulation']['contact_time_s'], 's')" "$out/summary.json"
