"""The switching-time study: its rows, determinism across worker counts, resuming, and surviving a kill."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import finger_lq as fl
from finger_lq import studies

LEADS = [0, 50, 100, 150]


def test_sweep_rows_and_paper_lead(tmp_path):
    sweep = studies.switching_time_sweep(leads_ms=LEADS, out=tmp_path / "s.csv", workers=2, progress=False)
    assert list(sweep["lead_ms"]) == LEADS
    assert np.allclose(sweep["t_switch_s"], 0.5 - np.array(LEADS) * 1e-3)
    # The paper's own lead (150 ms) succeeds: the force reaches lambda_ref and the posture theta0.
    i = LEADS.index(150)
    assert sweep["success"][i] == 1
    assert abs(sweep["final_lambda_N"][i] - 0.1) < 0.01
    # A switch at the planned contact (lead 0) leaves the free plan in charge until the fingertip touches;
    # every row has a located contact and a non-negative direction error.
    assert np.all(np.isfinite(sweep["contact_time_s"]))
    assert np.all(sweep["force_direction_error_deg"] >= 0)


def test_same_table_for_one_or_two_workers_and_after_resume(tmp_path):
    a = studies.switching_time_sweep(leads_ms=LEADS, out=tmp_path / "a.csv", workers=1, progress=False)
    studies.switching_time_sweep(leads_ms=LEADS[:2], out=tmp_path / "b.csv", workers=2, progress=False)
    b = studies.switching_time_sweep(leads_ms=LEADS, out=tmp_path / "b.csv", workers=2, progress=False)
    for k in studies.SWEEP_COLUMNS:
        # repr() round-trips doubles, and each task is deterministic: equal, not just close.
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    assert len((tmp_path / "b.csv").read_text().splitlines()) == 1 + len(LEADS)  # nothing ran twice


def test_a_killed_sweep_resumes_to_the_same_table(tmp_path):
    leads = list(range(0, 160, 10))
    straight = studies.switching_time_sweep(leads_ms=leads, out=tmp_path / "straight.csv", workers=2, progress=False)
    killed = tmp_path / "killed.csv"
    code = ("import finger_lq.studies as s, sys; "
            f"s.switching_time_sweep(leads_ms={leads!r}, out=sys.argv[1], workers=1, progress=False)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(killed)])
    deadline = time.time() + 60
    while time.time() < deadline and (not killed.exists() or len(killed.read_text().splitlines()) < 4):
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    rows_at_kill = len(killed.read_text().splitlines()) - 1
    assert 0 < rows_at_kill < len(leads), "the kill came too late to test a resume"
    resumed = studies.switching_time_sweep(leads_ms=leads, out=killed, workers=2, progress=False)
    for k in studies.SWEEP_COLUMNS:
        assert np.array_equal(straight[k], resumed[k], equal_nan=True), k


def test_sweep_plot_marks_the_human_figures(tmp_path):
    pytest.importorskip("matplotlib")
    sweep = studies.switching_time_sweep(leads_ms=LEADS, out=tmp_path / "s.csv", workers=2, progress=False)
    ax = studies.plot_switching_time(sweep)
    labels = [l.get_label() for l in ax.get_lines()]
    for name in studies.HUMAN_MARKERS_MS:
        assert name in labels
    assert "paper (150 ms)" in labels
    assert ax.get_xlabel() == "switch before planned contact [ms]"


def test_surface_uncertainty_is_deterministic_and_resumable(tmp_path):
    a = studies.surface_uncertainty(samples=12, seed=3, out=tmp_path / "a.csv", workers=2, progress=False)
    studies.surface_uncertainty(samples=5, seed=3, out=tmp_path / "b.csv", workers=1, progress=False)
    b = studies.surface_uncertainty(samples=12, seed=3, out=tmp_path / "b.csv", workers=2, progress=False)
    for k in studies.UNCERTAINTY_COLUMNS:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    assert len(a["sample"]) == 12 and 0 <= a["success_rate"] <= 1
    assert np.all(np.abs(a["surface_offset_m"]) <= 3e-3)
    # The simulation meets the shifted surface: a run without start noise touches it where it really is.
    c = fl.TaskConfig.paper()
    c.surface_shift = -2e-3  # the real surface 2 mm nearer than modelled
    r = fl.run_task(c)
    assert r.summary["simulation"]["contact_time_s"] < fl.run_task(fl.TaskConfig.paper()).summary["simulation"]["contact_time_s"]
    tip_x = r.column("tip_x_m")[r.column("phase") == 1]
    assert np.allclose(tip_x, -2e-3, atol=1e-9)  # Phi of the real surface held at 0 (1e-9 m, as in contact)


def test_force_and_full_success_criteria(tmp_path):
    force = studies.surface_uncertainty(samples=6, seed=3, out=tmp_path / "f.csv", workers=2, progress=False)
    full = studies.surface_uncertainty(samples=6, seed=3, out=tmp_path / "u.csv", workers=2, progress=False,
                                       criterion="full")
    assert np.array_equal(force["success"], force["force_success"])
    assert np.array_equal(full["success"], full["force_success"] * full["posture_success"])
    assert np.array_equal(force["force_success"], full["force_success"])  # same samples, same runs
    with pytest.raises(ValueError, match="criterion"):
        studies.surface_uncertainty(samples=1, out=tmp_path / "x.csv", criterion="posture")


def test_task_config_pickles_bit_for_bit():
    import pickle

    c = fl.TaskConfig.paper()
    c.theta_start_deg = np.array([78.4100000000001, 28.04, 28.09])  # not the shortest decimal of its radians
    c.surface_shift = 1.234567890123e-3
    c.lambda_ref = None
    d = pickle.loads(pickle.dumps(c))
    assert d.to_yaml() == c.to_yaml()
    assert np.array_equal(d.theta_start_deg, c.theta_start_deg) and d.lambda_ref is None
    assert fl.run_task(d).series_csv() == fl.run_task(c).series_csv()


def test_the_same_sweep_on_a_local_dask_cluster(tmp_path):
    """The study on a Dask cluster (two worker processes, started here: the tasks and their configs are
    pickled to them) gives the same table as local threads, and resumes the same way."""
    distributed = pytest.importorskip("distributed")
    local = studies.switching_time_sweep(leads_ms=LEADS, out=tmp_path / "local.csv", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        studies.switching_time_sweep(leads_ms=LEADS[:2], out=tmp_path / "dask.csv", progress=False,
                                     scheduler=cluster.scheduler_address)
        with distributed.Client(cluster) as client:
            on_dask = studies.switching_time_sweep(leads_ms=LEADS, out=tmp_path / "dask.csv", progress=False,
                                                   scheduler=client)
    for k in studies.SWEEP_COLUMNS:
        assert np.array_equal(local[k], on_dask[k], equal_nan=True), k


def test_study_command_writes_csv_and_plot(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "st"
    r = subprocess.run([sys.executable, "-m", "finger_lq", "study", "surface-uncertainty", "--samples", "4",
                        "--seed", "2", "--out", str(out), "--workers", "2"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "4 samples, success rate" in r.stdout
    assert (out / "surface_uncertainty.csv").exists() and (out / "surface_uncertainty.png").stat().st_size > 0
    assert "4/4" in r.stderr  # the progress bar
    bad = subprocess.run([sys.executable, "-m", "finger_lq", "study", "surface-uncertainty", "--samples", "0",
                          "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.strip() == "finger_lq-study: --samples: expected >= 1, got 0"


@pytest.mark.parametrize("n", [2, 5])
def test_surface_uncertainty_perturbs_every_joint_of_any_finger(n):
    # It assumed 3 joints: an IndexError for 2 links, and only 3 perturbations for more.
    c = fl.TaskConfig.paper()
    c.chain = fl.ChainParams.uniform(n)
    c.theta_start_deg = np.array([80.0, 40.0, 20.0, 20.0, 10.0][:n])
    c.theta0_deg = np.array([60.0, 30.0, 20.0, 20.0, 10.0][:n])
    row = studies.uncertainty_row(c, 0, seed=1, offset_range_m=1e-3, start_sigma_deg=1.0)
    names = [k for k in row if k.startswith("start_dtheta")]
    assert names == [f"start_dtheta{i + 1}_deg" for i in range(n)]
    assert list(row) == studies.uncertainty_columns(n)


def test_a_resume_file_of_another_table_is_refused(tmp_path):
    out = tmp_path / "s.csv"
    out.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(ValueError, match="holds a table with other columns"):
        studies.switching_time_sweep(leads_ms=[0], out=out, workers=1, progress=False)
    assert out.read_text() == "a,b,c\n1,2,3\n"  # not appended to
    # The study command says so and exits 2 (it appended and exited 0).
    (tmp_path / "switching_time.csv").write_text("x,y\n")
    r = subprocess.run([sys.executable, "-m", "finger_lq", "study", "switching-time", "--leads-ms", "0", "0", "10",
                        "--out", str(tmp_path), "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "holds a table with other columns" in r.stderr


def test_strategies_share_the_samples_and_sensing_removes_the_press(tmp_path):
    # Issue 15: every strategy runs the same draws (seed 1, samples 0-3: surfaces 1.0 and 2.9 mm nearer than modelled,
    # two within 1 mm); the rows of one strategy are those of surface_uncertainty's table with its settings applied.
    table = studies.surface_uncertainty_strategies(samples=4, seed=1, out=tmp_path / "s.csv", workers=2,
                                                   progress=False, strategies=("fixed_switch", "sensing"))
    assert list(table["case"]) == list(range(8))  # fixed_switch (index 0) then sensing (index 1) x 4 samples
    fixed, sensed = table["strategy"] == 0, table["strategy"] == 1
    assert np.array_equal(table["surface_offset_m"][fixed], table["surface_offset_m"][sensed])
    base = studies.surface_uncertainty(samples=4, seed=1, out=tmp_path / "b.csv", workers=2, progress=False)
    assert np.array_equal(base["peak_lambda_N"], table["peak_lambda_N"][fixed])
    # A surface 1-3 mm nearer is touched under the iLQR law: the fixed switch presses on (> 0.15 N), sensing does not.
    near = table["surface_offset_m"][fixed] < -1e-3
    assert near.any()
    assert np.all(table["peak_lambda_N"][fixed][near] > 0.15)
    assert np.all(table["peak_lambda_N"][sensed][near] <= 0.15)
    rows = studies.summarise_strategies(table)
    assert [r["strategy"] for r in rows] == list(studies.STRATEGIES)
    assert next(r for r in rows if r["strategy"] == "mpc")["meets_must_show"] == "not run"  # not in this table
    path = studies.write_strategy_summary(rows, tmp_path / "summary.csv")
    assert path.read_text().splitlines()[0].split(",") == studies.STRATEGY_SUMMARY_COLUMNS
    with pytest.raises(ValueError, match="strategies"):
        studies.surface_uncertainty_strategies(samples=1, out=tmp_path / "x.csv", strategies=("replanning",))


def test_the_mpc_strategies_replan_on_the_same_samples(tmp_path):
    # Issue 15 item 4 in the study: the mpc rows (strategy index 4, after the four before it) and MPC with sensing and
    # the approach servo (index 6, appended so that the committed rows keep their cases) run the same draws, re-plan
    # the free phase (their configs carry the keys); MPC with sensing holds the force without pulling on both samples
    # (sample 0 within 1 mm of the modelled surface, sample 1 1.0 mm nearer).
    table = studies.surface_uncertainty_strategies(samples=2, seed=1, out=tmp_path / "s.csv", workers=2,
                                                   progress=False, strategies=("mpc", "mpc_sensing_approach"))
    assert sorted(table["case"]) == [8, 9, 12, 13]
    mpc, both = table["strategy"] == 4, table["strategy"] == 6
    assert np.array_equal(table["surface_offset_m"][mpc], table["surface_offset_m"][both])
    assert np.all(table["force_success"][both] == 1) and np.all(table["pulling_samples"][both] == 0)
    c = studies.strategy_config(fl.TaskConfig.paper(), "mpc_sensing_approach")
    assert c.replan_every == studies.MPC_REPLAN_EVERY and c.replan_iterations == studies.MPC_REPLAN_ITERATIONS
    assert c.contact_switch == fl.ContactSwitch.touchdown_or_time and c.approach_speed == studies.APPROACH_SPEED_M_S
    r = fl.run_task(c)
    assert r.summary["free_phase_mpc"]["replans"] >= 1
    t = r.timings["replan_s"]
    assert t["count"] == r.summary["free_phase_mpc"]["replans"] and 0 < t["p50"] <= t["p99"] <= t["max"]
    assert t["control_period"] == c.dt


def test_strategy_config_sets_the_keys_of_issue_15():
    c = studies.strategy_config(fl.TaskConfig.paper(), "combined")
    assert c.contact_switch == fl.ContactSwitch.touchdown_or_time
    assert c.approach_speed == studies.APPROACH_SPEED_M_S and c.landing_weight == studies.LANDING_WEIGHT
    paper = studies.strategy_config(fl.TaskConfig.paper(), "fixed_switch")
    assert paper.contact_switch == fl.ContactSwitch.time and paper.approach_speed == 0 and paper.landing_weight == 0
    assert paper.replan_every == 0


def test_an_undefined_value_is_an_empty_cell_and_reads_back_as_nan(tmp_path):
    # A task that never touches down has no rise time: the table holds an empty cell (the CSV convention for a
    # missing value), never the text "nan", and the study reads it back as NaN. Rows come from a stand-in task
    # so that only the writer and the reader are under test.
    def row_of(lead):
        return {"lead_ms": lead, "lambda_rise_time_s": float("nan") if lead else 0.25, "success": 0}

    out = tmp_path / "t.csv"
    columns = ["lead_ms", "lambda_rise_time_s", "success"]
    studies._run_rows([0.0, 10.0], row_of, out, columns, "lead_ms", 1, False, "test")
    assert "nan" not in out.read_text().lower()
    table = studies.read_sweep(out, columns)
    assert table["lambda_rise_time_s"][0] == 0.25 and np.isnan(table["lambda_rise_time_s"][1])
