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
# The wheel carries what it needs: each of its ELF files (the extension, the CLI, the yaml-cpp it
# carries) may need only the C and C++ runtimes that every machine of this kind has and what the wheel
# itself holds, no shared library of a Debian -dev package (cpp/src/CMakeLists.txt).
unpacked="$(mktemp -d)"
python3 -m zipfile -e "${wheels[0]}" "$unpacked"
runtimes='^(linux-vdso|libc|libm|libstdc\+\+|libgcc_s|libpthread|libdl|librt|ld-linux-x86-64)\.so'
elf_files=0
while IFS= read -r -d '' f; do
  [[ "$(head -c 4 "$f" | tr -d '\0')" == $'\x7fELF' ]] || continue
  elf_files=$((elf_files + 1))
  # A library the wheel carries (resolved inside the unpacked wheel, through $ORIGIN) is allowed too.
  extra="$(ldd "$f" | awk -v inside="$unpacked/" 'index($3, inside) != 1 { name = $1; sub(".*/", "", name); print name }' |
    grep -Ev "$runtimes" || true)"
  if [[ -n "$extra" ]]; then
    echo "fresh install: ${f#"$unpacked"/} needs shared libraries the wheel does not carry: $(echo $extra)" >&2
    exit 1
  fi
done < <(find "$unpacked" -type f -print0)
if [[ $elf_files -lt 2 ]]; then
  echo "fresh install: expected the extension and the CLI in the wheel, found $elf_files ELF files" >&2
  exit 1
fi
echo "fresh install: the wheel's $elf_files ELF files need only the C and C++ runtimes and what the wheel carries"
venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --only-binary=:all: "${wheels[0]}"
out="$(mktemp -d)"
"$venv/bin/finger_lq" --config apps/paper.yaml --out "$out" --quiet
"$venv/bin/python" -c "import json, sys; s = json.load(open(sys.argv[1])); assert s['ok'], s; print('fresh install: ok, contact at', s['simulation']['contact_time_s'], 's')" "$out/summary.json"
