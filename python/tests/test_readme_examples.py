"""The README's code examples are files the tests build and run, so they cannot rot: the C++ one is
cpp/tests/consumer/main.cpp (ctest builds it against the installed package), the Python one is
examples/minimal.py (run here)."""
import re
import runpy
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def readme_block(language, marker):
    """The fenced block of `language` that follows the line containing `marker`."""
    text = (ROOT / "README.md").read_text()
    start = text.index(marker)
    m = re.compile(r"```" + language + r"\n(.*?)```", re.S).search(text, start)
    assert m, f"no ```{language} block after {marker!r} in README.md"
    return m.group(1)


def test_readme_cpp_example_is_the_consumer_test():
    assert readme_block("cpp", "<!-- example: cpp/tests/consumer/main.cpp -->") == (
        ROOT / "cpp/tests/consumer/main.cpp").read_text()


def test_readme_python_example_is_examples_minimal_and_runs(capsys):
    assert readme_block("python", "<!-- example: examples/minimal.py -->") == (ROOT / "examples/minimal.py").read_text()
    runpy.run_path(str(ROOT / "examples/minimal.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "contact at 0.36" in out and "ok = True" in out
