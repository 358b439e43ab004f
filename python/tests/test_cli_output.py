"""The CLI's output folder and exit status under hostile or careless use: the folder is replaced as
one set by one run at a time, the user's own files are never overwritten, and the exit status survives
a closed or full standard output."""
import fcntl
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
APPS = ROOT / "apps"
CLI = shutil.which("finger_lq")
pytestmark = pytest.mark.skipif(CLI is None and not os.environ.get("CI"), reason="the finger_lq CLI is not on PATH (pip install the package)")


def run(args, cwd=None, **kw):
    if "stdout" not in kw and "stderr" not in kw:
        kw["capture_output"] = True
    return subprocess.run([CLI, *args], text=True, cwd=cwd, timeout=120, **kw)


def test_a_second_run_writing_the_same_folder_is_told_so(tmp_path):
    out = tmp_path / "out"
    assert run(["--config", str(APPS / "paper.yaml"), "--out", str(out), "--quiet"]).returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # Another run holds the folder (its staging folder, locked, as a run in its write phase does).
    staging = tmp_path / ".out.finger_lq-staging"
    staging.mkdir()
    fd = os.open(staging, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        r = run(["--config", str(APPS / "paper.yaml"), "--out", str(out), "--quiet"])
    finally:
        os.close(fd)
    assert r.returncode == 1
    assert "is being written by another finger_lq run" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the first run's set, untouched


def test_the_users_own_task_file_is_never_overwritten(tmp_path):
    mine = tmp_path / "study"
    mine.mkdir()
    task = mine / "task.yaml"
    task.write_text("timing: {t_switch: 0.3}\n")
    r = run(["--config", str(task), "--out", str(mine), "--quiet"])
    assert r.returncode == 2 and "lies in the output folder" in r.stderr
    assert task.read_text() == "timing: {t_switch: 0.3}\n" and [p.name for p in mine.iterdir()] == ["task.yaml"]


def test_a_folder_with_other_files_is_refused_before_the_run(tmp_path):
    (tmp_path / "notes.txt").write_text("mine\n")
    r = run(["--config", str(APPS / "paper.yaml"), "--out", ".", "--quiet"], cwd=tmp_path)
    assert r.returncode == 1
    assert "holds files a run does not write (e.g. 'notes.txt')" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_a_run_that_fails_before_writing_leaves_no_folder(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("timing: {t_switch: 0.7}\n")  # after t_contact: refused
    out = tmp_path / "out"
    assert run(["--config", str(cfg), "--out", str(out), "--quiet"]).returncode == 2
    assert not out.exists()


def test_a_closed_stdout_keeps_the_exit_status(tmp_path):
    # A failed tap (surface out of reach) is exit 3 even when stdout is a pipe nobody reads (it was
    # SIGPIPE, 141); a successful run whose summary cannot be printed is an error, not exit 0.
    cfg = tmp_path / "miss.yaml"
    cfg.write_text("surface: {shift: 0.5}\n")
    for config, expected in ((cfg, 3), (APPS / "paper.yaml", 1)):
        proc = subprocess.Popen([CLI, "--config", str(config), "--out", str(tmp_path / f"o{expected}")],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        proc.stdout.close()  # the reader is gone before the summary is printed
        err = proc.stderr.read()
        assert proc.wait(timeout=120) == expected, err
        assert (tmp_path / f"o{expected}" / "summary.json").exists()


def test_a_full_stdout_is_an_error(tmp_path):
    with open("/dev/full", "w") as full:
        r = run(["--config", str(APPS / "paper.yaml"), "--out", str(tmp_path / "o")], stdout=full, stderr=subprocess.PIPE)
    assert r.returncode == 1 and "cannot write the summary to standard output" in r.stderr
    with open("/dev/full", "w") as full:
        assert run(["--schema"], stdout=full, stderr=subprocess.PIPE).returncode == 1


def test_plot_takes_a_folder_named_like_an_option(tmp_path):
    pytest.importorskip("matplotlib")
    r = run(["--config", str(APPS / "paper.yaml"), "--out=-h", "--quiet", "--plot"], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "-h" / "fig4_contact_force.png").stat().st_size > 10_000


def test_a_config_that_is_not_a_regular_file_is_refused(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    for path, what in ((tmp_path, "a directory"), (fifo, "a FIFO"), (Path("/dev/zero"), "a device")):
        r = run(["--config", str(path), "--out", str(tmp_path / "o"), "--quiet"])
        assert r.returncode == 2 and f"is not a regular file ({what})" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()
