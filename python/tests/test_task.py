"""The tapping task from Python: the same bytes as the CLI, zero-copy arrays, errors, and the figures."""
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import finger_lq as fl

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "apps" / "paper.yaml"
CLI = shutil.which("finger_lq")


@pytest.fixture(scope="module")
def paper():
    return fl.run_task(fl.load_task(str(PAPER)))


def test_python_and_cli_write_the_same_bytes(paper, tmp_path):
    if CLI is None and not os.environ.get("CI"):
        pytest.skip("the finger_lq CLI is not on PATH")
    cli_out = tmp_path / "cli"
    subprocess.run([CLI, "--config", str(PAPER), "--out", str(cli_out), "--quiet"], check=True, timeout=120)
    py_out = tmp_path / "py"
    written = paper.write(str(py_out))
    names = ["ilqr_trace.csv", "series.csv", "summary.json", "task.yaml", "timings.json"]
    assert sorted(Path(p).name for p in written) == names
    # Both run the same engine on the same config, and write 17 significant digits: bit for bit, every
    # file but timings.json (the measured times, kept apart for that reason).
    for name in names[:-1]:
        assert (py_out / name).read_bytes() == (cli_out / name).read_bytes(), name
    assert paper.series_csv().encode() == (cli_out / "series.csv").read_bytes()
    assert paper.summary_json().encode() == (cli_out / "summary.json").read_bytes()
    assert set(paper.timings["stages_s"]) == {"contact_design", "ilqr", "simulation", "total"}
    # One time per row of the trace (the header line aside), for each timed step of an iteration.
    for step in ("derivatives_s", "backward_s", "forward_s"):
        assert len(paper.timings["ilqr_iterations_s"][step]) == len(paper.trace_csv().splitlines()) - 1


def test_series_is_a_read_only_view_without_copy(paper):
    s = paper.series
    assert s.shape == (paper.series.shape[0], len(paper.columns))
    assert not s.flags.owndata and not s.flags.writeable
    lam = paper.column("lambda_N")
    assert not lam.flags.owndata
    assert np.array_equal(lam, s[:, paper.columns.index("lambda_N")])
    with pytest.raises(ValueError, match="no column 'lambda'"):
        paper.column("lambda")


def test_paper_results_from_python(paper):
    s = paper.summary
    assert paper.ok and s["ok"]
    sim = s["simulation"]
    # The README's tolerances (see cpp/tests/test_task.cpp for their reasons).
    assert abs(sim["final_lambda_N"] - 0.1) < 1e-3
    assert sim["final_posture_error_deg"] < 0.01
    assert sim["pulling_samples"] == 0
    assert sim["contact_time_s"] > paper.config.t_switch


def test_config_in_code_and_printed_cost():
    c = fl.TaskConfig.paper()
    c.lambda_ref = None  # eq. 54 as printed
    r = fl.run_task(c)
    # The solvers do their part, but nothing holds the force: not a success.
    assert r.summary["free_phase"]["converged"] and r.summary["simulation"]["status"] == "ok"
    assert not r.ok and not r.summary["ok"]
    assert r.summary["outcome"]["force_held"] is False and r.summary["outcome"]["posture_held"] is True
    assert r.summary["simulation"]["final_lambda_N"] < 0.02  # nothing holds the force
    assert r.summary["contact_design"]["lambda_ref_N"] is None


def test_progress_callback_and_schema():
    stages = []
    fl.run_task(fl.TaskConfig.paper(), progress=lambda stage, f: stages.append((stage, f)))
    assert stages[0][1] == 0 and stages[-1] == ("done", 1.0)
    assert "`free_phase.clearance_weight`" in fl.task_schema()


def test_clearance_method_is_a_task_field():
    # The paper task keeps its margin as a constraint (free_phase.clearance_method, default augmented_lagrangian) to
    # free_phase.clearance_tolerance; the penalty's summary has no such field (it is as before).
    c = fl.TaskConfig.paper()
    assert c.clearance_method == fl.ClearanceMethod.augmented_lagrangian and c.clearance_tolerance == 1e-8
    free = fl.run_task(c).summary["free_phase"]
    assert free["plan_max_clearance_violation_m"] <= 1e-8 and free["clearance_updates"] >= 1
    c.clearance_method = fl.ClearanceMethod.penalty
    assert "plan_max_clearance_violation_m" not in fl.run_task(c).summary["free_phase"]
    with pytest.raises(TypeError, match="clearance_method: expected a ClearanceMethod"):
        c.clearance_method = "penalty"


@pytest.mark.parametrize(
    "text, message",
    [
        ("timing:\n  t_swich: 0.3\n", "did you mean 't_switch'?"),
        ("timing: {dt: -0.001}\n", "timing.dt must be > 0"),
        ("timing:\n  dt: [0.001\n", "<string>:3:1: malformed YAML"),
    ],
)
def test_bad_yaml_is_value_error_with_the_engine_message(text, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        fl.load_task_yaml(text)


def test_bad_config_in_code_is_value_error():
    c = fl.TaskConfig.paper()
    c.t_switch = 0.7
    with pytest.raises(ValueError, match="timing.t_switch"):
        fl.run_task(c)
    with pytest.raises(ValueError, match="theta0_deg"):
        c.theta0_deg = np.array([60.0, np.nan, 30.0])


def test_replanning_from_python_reports_its_replans_and_names_bad_keys(paper):
    # Issue 15 item 4: free_phase.replan_every / replan_iterations as TaskConfig attributes; the summary gains the
    # free_phase_mpc block (only then: the paper's summary has none) and timings.json the re-plans' wall times.
    assert "free_phase_mpc" not in paper.summary and paper.timings["replan_s"]["count"] == 0
    c = fl.TaskConfig.paper()
    c.replan_every, c.replan_iterations = 10, 2
    r = fl.run_task(c)
    assert r.ok
    m = r.summary["free_phase_mpc"]
    assert (m["replan_every"], m["replan_iterations"], m["replans"], m["failed_replans"]) == (10, 2, 34, 0)
    t = r.timings["replan_s"]
    assert t["count"] == 34 and 0 < t["p50"] <= t["p99"] <= t["max"] and t["control_period"] == 1e-3
    for attr, value, field in (("replan_every", -1, "free_phase.replan_every"),
                               ("replan_iterations", 0, "free_phase.replan_iterations")):
        bad = fl.TaskConfig.paper()
        bad.replan_every = 10
        setattr(bad, attr, value)
        with pytest.raises(fl.InvalidArgument) as e:
            fl.run_task(bad)
        assert e.value.field == field and field in str(e.value)


def test_figures_have_the_papers_axes_and_markers(paper, tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    ax2 = fl.plot.joint_angles(paper)
    ax3 = fl.plot.joint_torques(paper)
    ax4 = fl.plot.contact_force(paper)
    for ax, ylabel in [(ax2, "joint angle [deg]"), (ax3, "joint torque [N m]"), (ax4, "contact force lambda [N]")]:
        assert ax.get_xlabel() == "time [ms]" and ax.get_ylabel() == ylabel
        labels = [line.get_label() for line in ax.get_lines()]
        assert "switch" in labels and "contact" in labels
    # The markers sit at the switch and at the located contact [ms].
    marks = {l.get_label(): l.get_xdata()[0] for l in ax3.get_lines() if l.get_label() in ("switch", "contact")}
    assert marks["switch"] == pytest.approx(350.0)
    assert marks["contact"] == pytest.approx(paper.summary["simulation"]["contact_time_s"] * 1e3)
    # Qualitative shapes: Fig. 2 ends at theta0; Fig. 4 rises from 0 to about lambda_ref and stays there.
    theta_lines = [l for l in ax2.get_lines() if l.get_label().startswith("theta")]
    assert len(theta_lines) == 3
    for line, target in zip(theta_lines, [60.0, 30.0, 36.8699]):
        assert abs(line.get_ydata()[-1] - target) < 0.01
    lam = next(l for l in ax4.get_lines() if l.get_label() == "lambda").get_ydata()
    assert lam[0] == 0 and abs(lam[-1] - 0.1) < 1e-3 and lam.min() >= 0
    paths = fl.plot.save_figures(paper, tmp_path / "fig")
    assert sorted(p.name for p in paths) == sorted(fl.plot.FIGURES)
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((tmp_path / "fig").glob("*.tmp*"))


def test_fingertip_path_and_animation(paper, tmp_path):
    pytest.importorskip("matplotlib")
    ax = fl.plot.fingertip_path(paper, times=(0.0, 0.5))
    labels = [line.get_label() for line in ax.get_lines()]
    assert {"fingertip path", "surface", "t = 0 ms", "t = 500 ms"} <= set(labels)
    gif = fl.plot.animate(paper, tmp_path / "tap.gif", fps=5, speed=1.0)
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_paper_figures_example_runs(tmp_path):
    # The example script users start from (examples/paper_figures.py) writes the CSVs and the four PNGs.
    pytest.importorskip("matplotlib")
    import runpy

    mod = runpy.run_path(str(ROOT / "examples" / "paper_figures.py"))
    result = mod["main"]([str(PAPER), "--out", str(tmp_path / "ex")])
    assert result.ok
    names = {p.name for p in (tmp_path / "ex").iterdir()}
    assert set(fl.plot.FIGURES) | {"series.csv", "summary.json", "ilqr_trace.csv", "task.yaml", "timings.json"} <= names
