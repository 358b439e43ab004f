"""The finger_lq CLI as a user runs it: exit codes, one-line errors, no partial output, and the
same bytes for the same config."""
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
APPS = ROOT / "apps"
CLI = shutil.which("finger_lq")
SET_NAMES = {"series.csv", "ilqr_trace.csv", "summary.json", "task.yaml", "timings.json"}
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
    assert sorted(p.name for p in out.iterdir()) == sorted(SET_NAMES)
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
    # Every file but timings.json (the wall-clock times) is the same bytes: README "Reproducible files".
    for name in sorted(SET_NAMES - {"timings.json"}):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert json.loads((a / "timings.json").read_text())["stages_s"]["total"] > 0
    assert "time_s" not in json.loads((a / "summary.json").read_text())
    assert not [c for c in (a / "ilqr_trace.csv").read_text().splitlines()[0].split(",") if c.endswith("_s")]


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


def test_a_failed_tap_is_exit_3_with_results_written(tmp_path):
    # The solvers succeed, the tap does not: the real surface lies 50 cm beyond the modelled one, out of reach.
    cfg = write_config(tmp_path, "surface: {shift: 0.5}\n")
    out = tmp_path / "out"
    r = run(["--config", str(cfg), "--out", str(out), "--quiet"])
    assert r.returncode == 3, r.stderr
    assert "the tap did not succeed: no contact" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] is False and summary["free_phase"]["converged"] is True
    assert summary["simulation"]["status"] == "ok"
    assert summary["outcome"]["touched_down"] is False and summary["outcome"]["succeeded"] is False
    assert (out / "series.csv").exists() and (out / "task.yaml").exists()


def test_a_run_without_a_final_force_prints_na_not_nan(tmp_path):
    # No contact, so no final force: the console says n/a where a number would be (summary.json writes null).
    cfg = write_config(tmp_path, "surface: {shift: 0.5}\n")
    r = run(["--config", str(cfg), "--out", str(tmp_path / "out")])
    assert r.returncode == 3, r.stderr
    final = next(line for line in r.stdout.splitlines() if line.startswith("final:"))
    assert "lambda n/a N" in final and "nan" not in r.stdout.lower()
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["simulation"]["final_lambda_N"] is None


def test_the_success_tolerances_are_task_keys(tmp_path):
    # The paper's tap ends ~2e-4 N off lambda_ref: a tolerance below that fails it on the force alone.
    cfg = write_config(tmp_path, "success: {lambda_tolerance: 1.0e-5}\n")
    out = tmp_path / "out"
    assert run(["--config", str(cfg), "--out", str(out), "--quiet"]).returncode == 3
    outcome = json.loads((out / "summary.json").read_text())["outcome"]
    assert outcome["force_held"] is False and outcome["posture_held"] is True
    assert outcome["lambda_tolerance_N"] == 1e-5
    assert "  lambda_tolerance: 1e-05\n" in (out / "task.yaml").read_text()


def test_readme_documents_every_task_key():
    # The README's key table is `finger_lq --schema` verbatim: a key added to the loader must reach the docs.
    r = run(["--schema"])
    assert r.returncode == 0
    readme = (ROOT / "README.md").read_text()
    assert r.stdout.strip() in readme


def test_a_killed_run_leaves_no_partial_file(tmp_path):
    """SIGKILL the CLI at delays spread over its whole run (the iLQR, the simulation and the writing of
    the three files): whatever is in the output folder afterwards is a complete file, and nothing else."""
    import random
    import signal
    import time

    ref = tmp_path / "ref"
    assert run(["--config", str(APPS / "paper.yaml"), "--out", str(ref), "--quiet"]).returncode == 0
    ref_series = (ref / "series.csv").read_bytes()
    ref_trace_rows = len((ref / "ilqr_trace.csv").read_bytes().splitlines())
    ref_summary_keys = set(json.loads((ref / "summary.json").read_text()))
    start = time.perf_counter()
    run(["--config", str(APPS / "paper.yaml"), "--out", str(tmp_path / "timing"), "--quiet"])
    duration = time.perf_counter() - start
    rng = random.Random(7)
    outcomes = {"killed, nothing written": 0, "killed, whole set written": 0, "finished": 0}
    for i in range(30):
        out = tmp_path / f"kill{i}"
        proc = subprocess.Popen([CLI, "--config", str(APPS / "paper.yaml"), "--out", str(out), "--quiet"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        # Delays from 0 to 1.2x a whole run, denser near its end, where the files are written.
        time.sleep(duration * min(1.2, rng.random() ** 0.3 * 1.2))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        names = sorted(p.name for p in out.iterdir()) if out.exists() else []
        # The folder is written as one set: nothing, or all four files (never some), and no temporary.
        assert names in ([], sorted(SET_NAMES)), names
        if "series.csv" in names:
            assert (out / "series.csv").read_bytes() == ref_series
        if "ilqr_trace.csv" in names:
            assert len((out / "ilqr_trace.csv").read_bytes().splitlines()) == ref_trace_rows
        if "summary.json" in names:
            assert set(json.loads((out / "summary.json").read_text())) == ref_summary_keys
        if "task.yaml" in names:
            assert (out / "task.yaml").read_bytes() == (ref / "task.yaml").read_bytes()
        if proc.returncode == 0:
            outcomes["finished"] += 1
        else:
            outcomes["killed, nothing written" if not names else "killed, whole set written"] += 1
    print(outcomes)
    assert outcomes["killed, nothing written"] > 0  # the kills did land during the run
    # A killed run may leave its hidden staging folder; the next run to that folder clears it.
    left = [p for p in tmp_path.iterdir() if p.name.endswith(".finger_lq-staging")]
    for staging in left:
        out = tmp_path / staging.name[1:-len(".finger_lq-staging")]
        assert run(["--config", str(APPS / "paper.yaml"), "--out", str(out), "--quiet"]).returncode == 0
        assert sorted(p.name for p in out.iterdir()) == sorted(SET_NAMES)
        assert not staging.exists()


def test_the_written_task_yaml_reruns_the_same_task(tmp_path):
    """task.yaml beside the results holds every key as run, each number the shortest decimal that reads
    back exactly (for a `_deg` key: whose conversion gives the same radians): --config on it reruns the
    same task, byte for byte, and writes the same task.yaml again."""
    a, b = tmp_path / "a", tmp_path / "b"
    cfg = write_config(tmp_path, "timing: {t_switch: 0.3}\nsurface: {contact: unilateral}\n"
                                 "start: {theta_deg: [78.41, 28.04, 28.09]}\n")
    assert run(["--config", str(cfg), "--out", str(a), "--quiet"]).returncode == 0
    text = (a / "task.yaml").read_text()
    for line in ["  t_switch: 0.3\n", "  contact: unilateral\n", "  theta_deg: [78.41, 28.04, 28.09]\n",
                 "  theta0_deg: [60, 30, 36.8698976458440", "  lambda_ref: 0.1\n"]:  # theta0_3 = acos(-0.6) - 90 deg
        assert line in text
    assert run(["--config", str(a / "task.yaml"), "--out", str(b), "--quiet"]).returncode == 0
    assert (b / "task.yaml").read_text() == text  # a fixed point
    assert (b / "series.csv").read_bytes() == (a / "series.csv").read_bytes()


def test_plot_flag_draws_the_figures_from_the_written_files(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "out"
    r = run(["--config", str(APPS / "paper.yaml"), "--out", str(out), "--quiet", "--plot"])
    assert r.returncode == 0, r.stderr
    for name in ["fig2_joint_angles.png", "fig3_joint_torques.png", "fig4_contact_force.png", "fingertip_path.png"]:
        assert (out / name).stat().st_size > 10_000, name
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left
    # The figures come from the files: the saved result reads back the same series as the run.
    import finger_lq as fl

    saved = fl.plot.load_result(out)
    np.testing.assert_array_equal(saved.column("lambda_N"), fl.run_task(fl.load_task(str(APPS / "paper.yaml"))).column("lambda_N"))
    ax = fl.plot.joint_torques(saved)
    assert {"switch", "contact"} <= {line.get_label() for line in ax.get_lines()}
    # A plotter that cannot run: exit 1, one line, the results still there.
    env = dict(os.environ, FINGER_LQ_PYTHON="/nonexistent/python3")
    bad = subprocess.run([CLI, "--config", str(APPS / "paper.yaml"), "--out", str(tmp_path / "b"), "--quiet", "--plot"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 1 and len(bad.stderr.strip().splitlines()) == 1 and "--plot" in bad.stderr
    assert (tmp_path / "b" / "series.csv").exists()
    assert run(["--config", str(APPS / "paper.yaml"), "--gif"]).returncode == 2
