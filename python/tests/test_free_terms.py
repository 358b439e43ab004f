"""The free phase's extra terms from Python (issue 17): Ilqr.set_surface_clearance (the clearance as a penalty),
Ilqr.set_landing_speed and Ilqr.solve_with_clearance (the clearance as a constraint, by the augmented Lagrangian).
With them the shipped paper task, clearance included, is rebuilt from Python and reproduces run_task's series bit
for bit; the constrained plan keeps its margin by the test's own evaluation of the constraint; and the penalty's
plan approaches it as the weight grows (an independent method: no multipliers)."""
import numpy as np
import pytest

import finger_lq as fl
from test_native_policy import task_laws


def plan_with_terms(cfg, chain, surface, cost, settings, x0, k_contact, engine="auto"):
    """The free phase as free_phase_stage.hpp solves it: the clearance as the constraint or the penalty
    (free_phase.clearance_method), the landing term beside it if on."""
    solver = fl.Ilqr(chain, cost, cfg.dt, k_contact, settings, engine=engine)
    clearance = fl.SurfaceClearanceSettings(cfg.clearance_weight, cfg.clearance_margin, cfg.clearance_ramp)
    if cfg.landing_weight > 0:
        solver.set_landing_speed(surface, fl.LandingSpeedSettings(cfg.landing_weight, cfg.landing_band))
    if cfg.clearance_method == fl.ClearanceMethod.augmented_lagrangian:
        al = fl.ClearanceLagrangianSettings()
        al.tolerance = cfg.clearance_tolerance
        plan, outcome = solver.solve_with_clearance(x0, surface, clearance, al)
        return plan, outcome
    solver.set_surface_clearance(surface, clearance)
    return solver.solve(x0), None


def rebuilt_run(cfg):
    """run_task's laws built from Python (test_native_policy.task_laws), with the free phase's terms."""
    chain, surface, x0, _, design, k_switch, s = task_laws(cfg, free_terms=False)
    k_contact = int(round(cfg.t_contact / cfg.dt))
    cost = fl.QuadraticCost.terminal_and_effort(design.linearisation.x0, cfg.free_r, cfg.free_qf)
    settings = fl.IlqrSettings()
    settings.mode, settings.max_iterations = cfg.free_mode, cfg.free_max_iterations
    plan, outcome = plan_with_terms(cfg, chain, surface, cost, settings, x0, k_contact)
    policy = fl.SwitchedPolicy(fl.IlqrPolicy(plan), fl.ConstrainedLqController(design), k_switch, 0, 1, k_switch)
    return fl.simulate(chain, surface, x0, policy, s), plan, outcome


def with_landing(cfg):
    cfg.landing_weight, cfg.landing_band = 1e-4, 4e-3  # the surface-strategies study's soft landing (studies.py)
    return cfg


def penalty(cfg):
    cfg.clearance_method = fl.ClearanceMethod.penalty
    return cfg


@pytest.mark.parametrize("variant", [lambda c: c, penalty, with_landing], ids=["shipped", "penalty", "landing"])
def test_the_paper_task_with_its_clearance_rebuilt_from_python_equals_run_task(variant):
    cfg = variant(fl.TaskConfig.paper())
    res = fl.run_task(cfg)
    assert res.ok, res.summary["outcome"]["failure"]
    r, plan, outcome = rebuilt_run(cfg)
    free = res.summary["free_phase"]
    if outcome is not None:
        assert outcome.satisfied and outcome.inner_iterations == free["iterations"]
        assert outcome.updates == free["clearance_updates"] and outcome.inner_solves == free["clearance_inner_solves"]
        assert outcome.max_violation == free["plan_max_clearance_violation_m"]
    # The last inner solve's cost history is what the task keeps (record_free_plan).
    assert plan.cost_history == res.ilqr_cost_history
    series, col = res.series, res.columns.index
    rows = series[series[:, col("t_s")] == series[:, col("step")] * cfg.dt]  # the control instants
    # The same fixed-size engine, the same terms and the same inputs as run_task's n = 3 path: the same arithmetic
    # in the same order, so the series are equal bit for bit (measured), not merely close.
    for pattern, arr in (("theta%d_rad", r.theta), ("tau%d_Nm", r.tau)):
        for j in range(3):
            np.testing.assert_array_equal(arr[:, j], rows[:, col(pattern % (j + 1))], err_msg=pattern % (j + 1))
    np.testing.assert_array_equal(r.lambda_[:, 0], rows[:, col("lambda_N")])


@pytest.fixture(scope="module")
def paper_problem():
    cfg = fl.TaskConfig.paper()
    chain, surface, x0, _, design, _, _ = task_laws(cfg, free_terms=False)
    cost = fl.QuadraticCost.terminal_and_effort(design.linearisation.x0, cfg.free_r, cfg.free_qf)
    clearance = fl.SurfaceClearanceSettings(cfg.clearance_weight, cfg.clearance_margin, cfg.clearance_ramp)
    return cfg, chain, surface, x0, cost, clearance


def clearance_values(cfg, chain, surface, clearance, x):
    """c_k = Phi(H(theta_k)) + margin_k for k < N, evaluated here from the plan's states (surface_clearance.hpp's
    definition: margin_k = margin min(1, (t_N - t_k) / ramp))."""
    N = x.shape[0] - 1
    tips = chain.fingertip_batch(x[:N, :3])
    phi = tips @ np.asarray(cfg.surface_normal) - cfg.surface_offset
    t_left = (N - np.arange(N)) * cfg.dt
    return phi + clearance.margin * np.minimum(1.0, t_left / clearance.ramp)


def test_the_constrained_plan_keeps_its_margin_and_the_paper_s_cost_alone_does_not(paper_problem):
    cfg, chain, surface, x0, cost, clearance = paper_problem
    N = int(round(cfg.t_contact / cfg.dt))
    settings = fl.ClearanceLagrangianSettings()
    plan, outcome = fl.Ilqr(chain, cost, cfg.dt, N).solve_with_clearance(x0, surface, clearance, settings)
    c = clearance_values(cfg, chain, surface, clearance, plan.x)
    assert outcome.satisfied and plan.converged
    # The outer loop stops once max c_k <= tolerance (1e-8 m); the test's own c_k is the same arithmetic up to the
    # fingertip's summation order, ~1e-17 m, far below the tolerance.
    assert c.max() <= settings.tolerance
    assert c.max() == pytest.approx(outcome.max_violation, abs=1e-15)  # 1e-15 m: round-off of a 0.1 m lever sum
    assert c.max() > -1e-6  # it binds (touches the margin) somewhere: the constraint is active, not vacuous
    free = fl.Ilqr(chain, cost, cfg.dt, N).solve(x0)  # eq. 53 alone swings ~2.3 mm through the surface
    assert clearance_values(cfg, chain, surface, clearance, free.x).max() > 1e-3


def test_stiffer_penalties_approach_the_constrained_plan(paper_problem):
    """The quadratic penalty's minimiser misses the constrained one by O(1/w) (its violation is nu / w for the
    multiplier nu): ten times the weight, about a tenth of the distance. Measured ratios ~10; the bound 4 leaves
    room for the O(1/w^2) terms at these weights."""
    cfg, chain, surface, x0, cost, clearance = paper_problem
    N = int(round(cfg.t_contact / cfg.dt))
    constrained, _ = fl.Ilqr(chain, cost, cfg.dt, N).solve_with_clearance(x0, surface, clearance)
    distances = []
    for w in (1e5, 1e6):
        solver = fl.Ilqr(chain, cost, cfg.dt, N)
        solver.set_surface_clearance(surface, fl.SurfaceClearanceSettings(w, clearance.margin, clearance.ramp))
        p = solver.solve(x0)
        assert p.converged
        distances.append(np.abs(p.u - constrained.u).max())
    assert distances[1] < distances[0] / 4
    assert distances[1] < 1e-2 * np.abs(constrained.u).max()


def test_the_terms_on_the_run_time_sized_engine_equal_the_fixed_size_ones(paper_problem):
    cfg, chain, surface, x0, cost, clearance = paper_problem
    N = int(round(cfg.t_contact / cfg.dt))
    a, oa = fl.Ilqr(chain, cost, cfg.dt, N).solve_with_clearance(x0, surface, clearance)
    b, ob = fl.Ilqr(chain, cost, cfg.dt, N, engine="dynamic").solve_with_clearance(x0, surface, clearance)
    assert oa.satisfied and ob.satisfied
    # The two engines sum in different orders (fixed-size unrolled against run-time loops): the plans agree to
    # round-off amplified by the solve, measured 1e-12 of the controls' scale; 1e-8 leaves room for an iteration
    # path that differs by one step, not for a different plan.
    np.testing.assert_allclose(b.u, a.u, rtol=0, atol=1e-8 * np.abs(a.u).max())


def test_removing_the_terms_gives_the_paper_s_cost_again(paper_problem):
    cfg, chain, surface, x0, cost, clearance = paper_problem
    N = int(round(cfg.t_contact / cfg.dt))
    solver = fl.Ilqr(chain, cost, cfg.dt, N)
    solver.set_surface_clearance(surface, clearance)
    solver.set_landing_speed(surface, fl.LandingSpeedSettings(1e-4))
    solver.clear_running_terms()
    assert solver.solve(x0).cost_history == fl.Ilqr(chain, cost, cfg.dt, N).solve(x0).cost_history


def test_bad_terms_raise_invalid_argument_naming_the_field(paper_problem):
    cfg, chain, surface, x0, cost, clearance = paper_problem
    solver = fl.Ilqr(chain, cost, cfg.dt, 100)
    pinned = fl.Constraint.pinned(np.zeros(2))
    with pytest.raises(fl.InvalidArgument, match="surface must be one line") as e:
        solver.set_surface_clearance(pinned, clearance)
    assert e.value.field == "surface"
    with pytest.raises(fl.InvalidArgument) as e:
        solver.solve_with_clearance(x0, surface, fl.SurfaceClearanceSettings(0.0))
    assert e.value.field == "clearance.weight"
    with pytest.raises(fl.InvalidArgument, match="margin"):
        solver.set_surface_clearance(surface, fl.SurfaceClearanceSettings(1e3, -1.0))
    bad = fl.ClearanceLagrangianSettings()
    bad.shrink = 2.0
    with pytest.raises(fl.InvalidArgument, match="shrink"):
        solver.solve_with_clearance(x0, surface, clearance, bad)
    with pytest.raises(fl.InvalidArgument, match="x0"):
        solver.solve_with_clearance(x0[:3], surface, clearance)


def test_the_settings_print_their_fields():
    assert repr(fl.SurfaceClearanceSettings(1e3, 5e-4, 0.15)) == \
        "SurfaceClearanceSettings(weight=1000, margin=0.0005, ramp=0.15)"
    assert repr(fl.LandingSpeedSettings(30.0)) == "LandingSpeedSettings(weight=30, band=0.003)"
    assert "tolerance=1e-08" in repr(fl.ClearanceLagrangianSettings())
