"""The finger_lq CLI as a user runs it: exit codes, one-line errors, no partial output, and the
same bytes for the same config."""
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
APPS = ROOT / "apps"
CLI = shutil.which("finger_lq")
# Skipped only outside CI: in CI a missing CLI is an install bug and must fail.
pytestmark = pytest.mark.skipif(CLI is None and not os.environ.get("CI"), reason="the finger_lq CLI is not on PATH (pip install the package)")


def run(args, cwd=None):
    return subprocess.run([CLI, *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def write_config(tmp_path, text, name="task.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_paper_task_writes_outputs_and_exits_zero(tmp_path):
    out = tmp_path / "out"
    r = run(["--config", str(APPS / "paper.yaml"), "--out", str(out), "--quiet"])
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""  # --quiet
    assert sorted(p.name for p in out.iterdir()) == ["ilqr_trace.csv", "series.csv", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["free_phase"]["converged"]
    header = (out / "series.csv").read_text().splitlines()[0].split(",")
    for col in ["t_s", "phase", "controller", "theta1_rad", "thetadot3_rad_s", "tau2_Nm", "lambda_N", "tip_x_m",
                "phi_m", "force_x_N", "force_y_N", "pulling"]:
        assert col in header


def test_same_config_gives_the_same_bytes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert run(["--config", str(APPS / "paper.yaml"), "--out", str(a), "--quiet"]).returncode == 0
    assert run(["--config", str(APPS / "paper.yaml"), "--out", str(b), "--quiet"]).returncode == 0
    assert (a / "series.csv").read_bytes() == (b / "series.csv").read_bytes()
    assert (a / "ilqr_trace.csv").read_bytes().splitlines()[0] == (b / "ilqr_trace.csv").read_bytes().splitlines()[0]


@pytest.mark.parametrize(
    "text, message",
    [
        ("timing:\n  dt: [0.001\n", "malformed YAML"),
        ("timing:\n  t_swich: 0.3\n", "unknown key (did you mean 't_switch'?)"),
        ("start: {theta_deg: [1, 2]}\n", "start.theta_deg must have size 3, got 2"),
        ("model: {masses: [0.05, -1, 0.03]}\n", "masses[1] must be > 0"),
        ("model: {lengths: [0.06, 0, 0.05]}\n", "lengths[1] must be > 0"),
        ("timing: {dt: -0.001}\n", "timing.dt must be > 0"),
        ("timing: {dt: .nan}\n", "timing.dt: expected a finite number"),
        ("timing: {t_switch: 0.7}\n", "timing.t_switch must lie in [0, t_contact]"),
        ("start: {theta_deg: [60, 30, 30]}\n", "puts the fingertip on or through the surface"),
        ("- just\n- a list\n", "expected a mapping of sections"),
    ],
)
def test_bad_config_is_one_line_exit_2_and_no_output(tmp_path, text, message):
    cfg = write_config(tmp_path, text)
    out = tmp_path / "out"
    r = run(["--config", str(cfg), "--out", str(out)])
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("finger_lq: ")
    assert message in lines[0]
    assert not out.exists() or not any(out.iterdir())


def test_malformed_yaml_names_line_and_column(tmp_path):
    cfg = write_config(tmp_path, "timing:\n  dt: [0.001\n")
    r = run(["--config", str(cfg), "--out", str(tmp_path / "o")])
    assert f"{cfg}:3:1: malformed YAML" in r.stderr


def test_missing_config_file_and_missing_option(tmp_path):
    r = run(["--config", str(tmp_path / "nope.yaml")])
    assert r.returncode == 2 and "cannot read file" in r.stderr
    r = run([])
    assert r.returncode == 2 and "--config is required" in r.stderr


def test_unwritable_output_directory_fails_before_work(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run(["--config", str(APPS / "paper.yaml"), "--out", str(blocker / "sub")])
    assert r.returncode == 1
    assert "output directory" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_schema_lists_every_key_with_units():
    r = run(["--schema"])
    assert r.returncode == 0
    for key in ["`timing.t_switch`", "`contact_phase.lambda_ref`", "`start.theta_deg`", "`model.masses`"]:
        assert key in r.stdout


def test_iteration_limit_is_exit_3_with_results_written(tmp_path):
    cfg = write_config(tmp_path, "free_phase: {max_iterations: 1}\n")
    out = tmp_path / "out"
    r = run(["--config", str(cfg), "--out", str(out), "--quiet"])
    assert r.returncode == 3
    assert "did not converge" in r.stderr
    assert (out / "series.csv").exists() and (out / "summary.json").exists()
    assert json.loads((out / "summary.json").read_text())["free_phase"]["converged"] is False


def test_readme_documents_every_task_key():
    # The README's key table is `finger_lq --schema` verbatim: a key added to the loader must reach the docs.
    r = run(["--schema"])
    assert r.returncode == 0
    readme = (ROOT / "README.md").read_text()
    assert r.stdout.strip() in readme
