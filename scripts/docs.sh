#!/usr/bin/env bash
# Builds the documentation (docs/ -> docs/_build/html): the API reference from the installed package's
# docstrings and type stubs, the pages, and the tutorial notebook, which is executed during the build.
# Any Sphinx warning is an error. Needs the package installed (scripts/setup.sh). The docs' own packages
# (requirements-docs.txt) go into a virtual environment that sees the installed package
# (--system-site-packages), so they never change the system Python's packages; they are installed only
# when missing. DOCS_VENV picks that environment (default build/docs-venv).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${DOCS_VENV:-build/docs-venv}"
python="$venv/bin/python"
t0=$SECONDS
[[ -x "$python" ]] || python3 -m venv --system-site-packages "$venv"
# The requirements this environment does not satisfy (the same check as setup.sh's).
missing="$("$python" scripts/missing_requirements.py -r requirements-docs.txt)"
if [[ -n "$missing" ]]; then
  echo "docs: installing $(echo $missing)"
  "$python" -m pip install -q -r requirements-docs.txt
fi
t1=$SECONDS
echo "docs: requirements ready in $((t1 - t0)) s"
"$python" -c "import finger_lq" 2>/dev/null || {
  echo "docs: finger_lq is not importable from $python (run scripts/setup.sh first)" >&2
  exit 1
}
# The notebooks are stored without outputs (the build makes them): one saved with outputs is refused.
"$python" - docs/*.ipynb <<'PY'
import json, sys
for path in sys.argv[1:]:
    cells = json.load(open(path))["cells"]
    if any(c.get("outputs") or c.get("execution_count") for c in cells if c["cell_type"] == "code"):
        sys.exit(f"docs: {path} is stored with outputs; clear them (Jupyter: Edit > Clear Outputs of All Cells)")
PY
rm -rf docs/_build/html docs/_build/doctrees docs/_build/jupyter_execute
# -W --keep-going: every warning is reported, and any fails the build. -j1: the notebook's kernel and the
# engine's threads have the cores.
"$python" -m sphinx -W --keep-going -b html docs docs/_build/html -q
echo "docs: built in $((SECONDS - t1)) s (requirements $((t1 - t0)) s): docs/_build/html/index.html"
