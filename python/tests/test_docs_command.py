"""`python -m finger_lq docs` prints the built pages' index, found from the working directory up, or says
how to build them (exit 1); anything after `docs` is a usage error (exit 2)."""
import subprocess
import sys


def run(cwd, *args):
    return subprocess.run([sys.executable, "-m", "finger_lq", "docs", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=60)


def test_prints_the_built_index_from_a_subfolder(tmp_path):
    index = tmp_path / "docs" / "_build" / "html" / "index.html"
    index.parent.mkdir(parents=True)
    index.write_text("<html></html>")
    (tmp_path / "docs" / "conf.py").write_text("")
    r = run(tmp_path / "docs")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(index.resolve())


def test_an_unbuilt_clone_is_told_the_command(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "conf.py").write_text("")
    r = run(tmp_path)
    assert r.returncode == 1 and r.stdout == ""
    assert "bash scripts/docs.sh" in r.stderr and str(tmp_path.resolve()) in r.stderr


def test_outside_a_clone_it_says_where_the_pages_are_built(tmp_path):
    r = run(tmp_path)
    assert r.returncode == 1 and "docs/_build/html/index.html" in r.stderr


def test_extra_arguments_are_a_usage_error(tmp_path):
    assert run(tmp_path, "extra").returncode == 2
