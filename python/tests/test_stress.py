"""Seeded randomized stress of the whole task: random start postures, surfaces, weights, horizons and switch
times, including nasty ones (near-singular postures, a start almost on the surface, huge and tiny weights).
Every run must end with a status and finite outputs, or one clear ValueError; the robust iLQR's cost never
increases; Phi stays within tolerance in contact. The count of tasks and their outcomes is printed (-s)."""
import collections
import math

import numpy as np
import pytest

import finger_lq as fl

SEED = 20261215
TASKS = 300  # ~30 ms each on the paper's finger at these horizons


def random_config(rng, i):
    c = fl.TaskConfig.paper()
    kind = i % 6
    c.dt = float(rng.choice([1e-3, 2e-3]))
    c.t_contact = c.dt * int(rng.integers(100, 300))
    c.t_final = c.t_contact + c.dt * int(rng.integers(20, 120))
    c.t_switch = c.dt * int(rng.integers(0, round(c.t_contact / c.dt) + 1))
    c.substeps = int(rng.integers(1, 8))
    c.free_max_iterations = 60
    c.theta0_deg = np.array([60.0, 30.0, 36.8699]) + rng.normal(0, 3, 3)
    c.project_theta0 = True  # a perturbed theta0 is off the surface: use its projection
    start = np.array([78.41, 28.04, 28.09]) + rng.normal(0, 5, 3)
    if kind == 1:  # near-singular: the finger almost straight
        start = np.array([100.0, 0.5, 0.3]) + rng.normal(0, 0.2, 3)  # fingertip 3 cm on the free side
        c.theta0_deg = np.array([88.0, 1.0, 1.0])
    if kind == 2:  # huge and tiny weights
        c.free_r = float(10.0 ** rng.uniform(-9, 1))
        c.contact_r1 = float(10.0 ** rng.uniform(-8, 2))
        c.contact_r2 = float(10.0 ** rng.uniform(-9, 1))
        c.contact_qf = float(10.0 ** rng.uniform(-3, 4))
    if kind == 3:  # a tilted, shifted surface
        a = rng.uniform(-0.4, 0.4)
        c.surface_normal = np.array([math.cos(a), math.sin(a)])
        c.surface_offset = float(rng.uniform(-0.004, 0.004))
    if kind == 4:  # unilateral contact, bouncy impacts
        c.contact_model = fl.ContactModel.Unilateral
        c.restitution = float(rng.uniform(0, 0.8))
        c.lambda_ref = float(rng.uniform(-0.05, 0.3))
    c.theta_start_deg = start
    if kind == 5:  # a start almost on the surface: pull the start to ~0.1 mm from it along the surface normal
        chain = fl.Chain(c.chain)
        n = np.asarray(c.surface_normal) / np.linalg.norm(c.surface_normal)
        th = np.radians(c.theta0_deg)
        for _ in range(20):  # move theta from theta0 so that Phi = -1e-4 m (Gauss-Newton on Phi)
            phi = n @ chain.fingertip(th) - c.surface_offset + 1e-4
            J = n @ chain.jacobian(th)
            th = th - J * phi / (J @ J)
        c.theta_start_deg = np.degrees(th)
    return c


def test_random_tasks_end_with_a_status_and_finite_outputs():
    rng = np.random.default_rng(SEED)
    outcomes = collections.Counter()
    for i in range(TASKS):
        c = random_config(rng, i)
        try:
            r = fl.run_task(c)
        except ValueError as e:  # a clear, one-line rejection naming the key is a legal outcome
            msg = str(e)
            assert msg and "\n" not in msg, msg
            outcomes["rejected: " + msg.split(" (")[0]] += 1
            continue
        s = r.summary
        outcomes[f"ilqr {s['free_phase']['status']}, sim {s['simulation']['status']}"] += 1
        rows = r.series
        if s["simulation"]["status"] == "ok":
            assert np.isfinite(rows).all(), f"task {i}: NaN in a successful run"
        else:
            assert len(rows) >= 1 and np.isfinite(rows).all()  # the rows before a failure, all finite
        # Robust mode never increases the cost (iLQR line search acceptance).
        hist = np.asarray(r.ilqr_cost_history)
        assert np.all(np.diff(hist) <= 0), f"task {i}: the robust iLQR cost increased"
        # Phi stays at zero in contact: projection after every substep, to 1e-9 m (the simulator's tolerance
        # scale, see cpp/tests/test_task.cpp).
        phase, phi = r.column("phase"), r.column("phi_m")
        if (phase == 1).any():
            assert np.abs(phi[phase == 1]).max() < 1e-9, f"task {i}"
        # The written CSV holds no NaN (the engine refuses to write one).
        assert "nan" not in r.series_csv().lower()
    print(f"\n{TASKS} random tasks (seed {SEED}):")
    for k, v in sorted(outcomes.items()):
        print(f"  {v:3d}  {k}")
    assert sum(outcomes.values()) == TASKS
