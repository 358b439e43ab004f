"""A point contact with friction from Python (issue 19): the task keys, the summary's friction block, the series'
extra columns, a task file's round trip and the two figures."""
import math
from pathlib import Path

import numpy as np
import pytest

import finger_lq as fl

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def directed():
    task = fl.TaskConfig.paper()
    task.friction = 0.8
    task.force_angle_deg = 20.0
    return fl.run_task(task)


def test_the_summary_reports_the_force_vector(directed):
    f = directed.summary["friction"]
    assert f["mu"] == 0.8 and f["force_angle_deg"] == pytest.approx(20.0, abs=1e-12)
    ref = [0.1 * math.cos(math.radians(20)), 0.1 * math.sin(math.radians(20))]
    assert f["force_ref_N"] == pytest.approx(ref, abs=1e-15)
    # Issue 19's bounds on the force: direction within 0.5 deg, magnitude within 1e-3 N of the reference.
    assert f["direction_error_deg"] <= 0.5
    assert f["magnitude_error_N"] <= 1e-3
    assert math.degrees(math.atan2(f["final_force_N"][1], f["final_force_N"][0])) == pytest.approx(
        20.0, abs=0.5)
    assert f["liftoff_events"] == 0
    assert directed.summary["contact_design"]["reduced_state_size"] == 2
    # The series: lambda_t and the mode (0 free, 1 stick, 2 slip) after the frictionless columns.
    assert directed.columns[-2:] == ["lambda_t_N", "contact_mode"]
    assert directed.column("contact_mode")[-1] == 1
    assert directed.column("lambda_t_N")[-1] == f["final_force_N"][1]


def test_the_shipped_friction_task_meets_issue_19s_bounds():
    # apps/paper_friction.yaml (mu = 0.8, the force 20 deg off the normal, the contact law 10 ms before contact):
    # issue 19's must-show. Bounds are the issue's: direction 0.5 deg, magnitude 1e-3 N, posture 0.01 deg, no slip.
    task = fl.load_task(ROOT / "apps" / "paper_friction.yaml")
    assert task.t_switch == pytest.approx(0.49, abs=1e-12)
    r = fl.run_task(task)
    f, sim = r.summary["friction"], r.summary["simulation"]
    assert r.ok and r.summary["outcome"]["succeeded"]
    assert f["direction_error_deg"] <= 0.5
    assert f["magnitude_error_N"] <= 1e-3
    assert sim["final_posture_error_deg"] <= 0.01
    # No slip at all: the touchdown itself sticks (its impulse lies in the cone), so there is nothing to re-stick.
    assert f["slip_events"] == 0 and f["stick_events"] == 0 and f["liftoff_events"] == 0
    mode = r.column("contact_mode")
    touching = np.flatnonzero(mode > 0)
    assert touching.size > 0 and np.all(mode[touching[0]:] == 1)
    assert f["max_cone_ratio"] < 1


def test_a_late_switch_is_what_keeps_the_posture_with_friction():
    # The reason the shipped file switches late: at the paper's switch (150 ms before contact) the same task lands
    # sliding and sticks off theta0's contact point, past issue 19's 0.01 deg posture bound. This fails if a change
    # makes the paper's switch meet the bound (then the shipped file's late switch needs revisiting).
    task = fl.load_task(ROOT / "apps" / "paper_friction.yaml")
    task.t_switch = 0.35
    r = fl.run_task(task)
    assert r.summary["friction"]["slip_events"] >= 1
    assert r.summary["simulation"]["final_posture_error_deg"] > 0.01


def test_the_switching_study_measures_the_direction_from_the_reference():
    # The switching-time study's force_direction_error_deg is the force's angle just after touchdown from its
    # reference direction (the normal turned by force_angle_deg), not from the normal: a sticking touchdown
    # under the contact law pushes within a few degrees of the reference (20 deg off the normal here).
    from finger_lq import studies

    task = fl.load_task(ROOT / "apps" / "paper_friction.yaml")
    row = studies.switching_row(task, 10.0)
    assert row["t_switch_s"] == pytest.approx(0.49, abs=1e-12)
    assert row["force_direction_error_deg"] < 5.0  # 1.5 deg measured; from the normal it would be ~18.5
    assert row["success"] == 1
    frictionless = studies.switching_row(fl.TaskConfig.paper(), 150.0)
    # Along the normal by construction: only round-off, which acos turns from eps in the cosine into
    # sqrt(2 eps) rad = 1.2e-6 deg.
    assert frictionless["force_direction_error_deg"] <= 1e-5


def test_friction_runs_for_a_four_link_finger():
    # The point contact for n != 3 (the run-time-sized engine): the paper's finger with its last link split in two
    # (lengths 0.06, 0.06, 0.025, 0.025 m; the last mass halved onto the two ends), the new joint straight at theta0,
    # so the fingertip's target is the paper's. The pinned fingertip leaves 2 (n - 2) = 4 reduced states.
    task = fl.load_task(ROOT / "apps" / "paper_friction.yaml")
    chain = fl.ChainParams.paper()
    chain.lengths = np.array([0.06, 0.06, 0.025, 0.025])
    chain.masses = np.array([0.05, 0.05, 0.015, 0.015])
    chain.com_offsets = chain.lengths
    chain.inertias = np.zeros(4)
    task.chain = chain
    task.theta_start_deg = np.array([78.41, 28.04, 28.09, 0.0])
    task.thetadot_start_deg_s = np.zeros(4)
    task.theta0_deg = np.array([60.0, 30.0, 36.86989764584401, 0.0])
    r = fl.run_task(task)
    f = r.summary["friction"]
    assert r.summary["contact_design"]["reduced_state_size"] == 4
    assert r.summary["outcome"]["succeeded"]  # touched down, held the force and the posture, never pulled
    assert f["direction_error_deg"] <= 0.5 and f["magnitude_error_N"] <= 1e-3  # issue 19's force bounds
    assert f["liftoff_events"] == 0
    # Once stuck the fingertip stays on its stick point: after every contact substep the friction simulator
    # projects the posture onto the pinned constraint (to 1e-13, SimSettings.projection_tolerance), so what is left
    # is round-off (2.6e-15 m measured); 1e-9 m is issue 19's bound, as cpp/tests/test_friction.cpp asserts for n = 3.
    mode = r.column("contact_mode")
    stuck = np.flatnonzero(mode == 1)
    assert stuck.size > 0 and np.all(mode[stuck[0]:] == 1)
    tip = np.column_stack([r.column("tip_x_m"), r.column("tip_y_m")])[stuck[0]:]
    assert np.abs(tip - tip[0]).max() <= 1e-9
    # Not asserted: r.ok. The free phase's iLQR stops at its iteration limit for this redundant finger (its plan
    # reaches the target: the tap succeeds), a convergence matter of the longer chains (issue 16), not friction's.


def test_without_friction_there_is_no_friction_block():
    r = fl.run_task(fl.TaskConfig.paper())
    assert "friction" not in r.summary
    assert "contact_mode" not in r.columns


def test_the_keys_round_trip_and_bad_values_name_themselves(tmp_path):
    text = fl.TaskConfig.paper()
    path = tmp_path / "t.yaml"
    path.write_text("surface:\n  friction: 0.5\ncontact_phase:\n  force_angle_deg: -12.5\n")
    task = fl.load_task(str(path))
    assert task.friction == 0.5 and task.force_angle_deg == pytest.approx(-12.5, abs=1e-12)
    assert text.friction == 0 and text.force_angle_deg == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text("contact_phase:\n  force_angle_deg: 10\n")  # a tangential force on a frictionless line
    with pytest.raises(fl.InvalidArgument) as e:
        fl.run_task(fl.load_task(str(bad)))
    assert e.value.field == "contact_phase.force_angle_deg"



def test_the_force_reference_as_a_vector(tmp_path):
    path = tmp_path / "v.yaml"
    path.write_text("surface:\n  friction: 0.8\ncontact_phase:\n  force_vector_N: [0.12, 0.09]\n")
    task = fl.load_task(str(path))
    assert task.force_vector_N == [0.12, 0.09]  # as given, to the bit
    # |(0.12, 0.09)| = 0.15 N at atan2(0.09, 0.12): a few ulp of sqrt and atan2 (1e-12 is far above them)
    assert task.lambda_ref == pytest.approx(0.15, abs=1e-12)
    assert task.force_angle_deg == pytest.approx(36.86989764584401, abs=1e-12)
    c = fl.TaskConfig.paper()
    c.friction = 0.8
    c.force_vector_N = [0.09, 0.03]  # sets lambda_ref and the angle with it
    assert c.lambda_ref == pytest.approx((0.09**2 + 0.03**2) ** 0.5, abs=1e-15)
    c.lambda_ref = 0.1  # now disagreeing: refused, naming the vector
    with pytest.raises(fl.InvalidArgument) as e:
        fl.run_task(c)
    assert e.value.field == "contact_phase.force_vector_N"
    c.force_vector_N = None
    assert c.force_vector_N is None

def test_the_force_figures(directed, tmp_path):
    plot = pytest.importorskip("finger_lq.plot")
    pytest.importorskip("matplotlib")
    axes = plot.force_vector(directed)
    labels = [line.get_label() for line in axes[0].get_lines()]
    assert "reference" in labels and "cone" in labels
    ax = plot.force_arrows(directed)
    assert ax.get_title().startswith("Fingertip force")
    paths = plot.save_figures(directed, tmp_path)
    assert {Path(p).name for p in paths} >= {"force_vector.png", "force_arrows.png"}
    with pytest.raises(ValueError):
        plot.force_vector(fl.run_task(fl.TaskConfig.paper()))


def test_the_force_direction_study(tmp_path):
    from finger_lq import studies

    table = studies.force_direction_study(mus=(0.8,), angles_deg=(20, 60), out=tmp_path / "fd.csv", workers=2,
                                          progress=False)
    assert list(table["angle_deg"]) == [20.0, 60.0]
    # 20 deg lies inside the cone (atan 0.8 = 38.7 deg) and is achieved (the must-show run); 60 deg is outside
    # it: the contact slides and the force ends on the cone's edge, not at the reference.
    assert list(table["inside_cone"]) == [1, 0]
    assert table["success"][0] == 1 and table["success"][1] == 0
    assert table["slip_events"][1] >= 1
    assert abs(math.degrees(math.atan2(table["final_lambda_t_N"][1], table["final_lambda_n_N"][1])) -
               math.degrees(math.atan(0.8))) < 1.0
    fig = studies.plot_force_direction(table)
    assert len(fig.axes) == 2
