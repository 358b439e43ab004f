"""Native policies (issue 17, item 1): IlqrPolicy, ConstrainedLqController and a SwitchedPolicy of them, handed to
simulate(), run in C++ with no Python call per step. Checked against the same law written in numpy (the same
gains, read back from the result and the controller), against the Python-callable protocol of the same objects,
against the run-time-sized engine, and against run_task's own series; the design and the controller on the
fixed-size engine (n = 3) against the run-time-sized one; and wrong-sized policies as InvalidArgument."""
import threading

import numpy as np
import pytest

import finger_lq as fl

DEG = np.pi / 180
THETA0 = np.array([60 * DEG, 30 * DEG, np.arccos(-0.6) - 90 * DEG])  # on x = 0 (docs/reference_problem.md)
START = np.array([78.41, 28.04, 28.09]) * DEG
SERIES = ("theta", "thetadot", "tau", "lambda_", "tip", "tip_velocity", "phi", "phidot", "force")


def task_laws(cfg, engine="auto", free_terms=True):
    """The laws of run_task's simulation as cpp/src/task/ builds them, from Python: the contact design of eq. 54
    over the steps from t_switch (contact_design_stage.hpp) and the free-phase plan of eq. 53 towards its
    equilibrium over the steps to t_contact (free_phase_stage.hpp), here without the clearance and landing terms
    (cfg.clearance_weight and landing_weight must be 0; test_free_terms.py plans with them: free_terms=False
    leaves the plan out). The paper finger's weights are its design weights (no scaling)."""
    if free_terms:
        assert cfg.clearance_weight == 0 and cfg.landing_weight == 0
    _, theta_start, _, theta0 = cfg.__getstate__()  # the angles in radians as the task holds them (no degree trip)
    chain = fl.Chain(cfg.chain)
    surface = fl.Constraint.line(cfg.surface_normal, cfg.surface_offset)
    k_switch, k_contact, steps = (int(round(t / cfg.dt)) for t in (cfg.t_switch, cfg.t_contact, cfg.t_final))
    lq = fl.ConstrainedLqSettings.paper(3, 1, cfg.dt, steps - k_switch)  # contact_phase.horizon: switch_to_end
    lq.linearisation.projection = fl.EquilibriumProjection.GAUSS_NEWTON if cfg.project_theta0 else \
        fl.EquilibriumProjection.NONE
    lq.P = cfg.dt * cfg.contact_r1 * np.eye(1)
    lq.R = cfg.dt * cfg.contact_r2 * np.eye(3)
    lq.Qf = cfg.contact_qf * np.eye(6)
    lq.discretisation = cfg.contact_discretisation
    lq.lambda_ref = np.array([cfg.lambda_ref])
    lq.u_ref_at_equilibrium = cfg.contact_torque_reference == fl.TorqueReference.equilibrium
    design = fl.design_constrained_lq(chain, surface, theta0, np.array([cfg.lambda0]), lq, engine=engine)
    cost = fl.QuadraticCost.terminal_and_effort(design.linearisation.x0, cfg.free_r, cfg.free_qf)
    settings = fl.IlqrSettings()
    settings.mode, settings.max_iterations = cfg.free_mode, cfg.free_max_iterations
    x0 = np.r_[theta_start, np.zeros(3)]
    plan = fl.Ilqr(chain, cost, cfg.dt, k_contact, settings, engine=engine).solve(x0) if free_terms else None
    s = fl.SimSettings()
    s.dt, s.substeps, s.t_final, s.restitution, s.contact_model = (cfg.dt, cfg.substeps, cfg.t_final, cfg.restitution,
                                                                   cfg.contact_model)
    return chain, surface, x0, plan, design, k_switch, s


def paper_without_clearance():
    cfg = fl.TaskConfig.paper()
    cfg.clearance_weight = 0.0
    return cfg


@pytest.fixture(scope="module")
def laws():
    """The paper's tapping run without the clearance penalty: the plan cuts the corner and touches down at 285 ms,
    before the switch at 350 ms, so the free-phase law presses on the surface for 65 ms (a harder run than the
    paper's for the comparisons: both laws act in contact, with an impact between)."""
    chain, surface, x0, plan, design, k_switch, s = task_laws(paper_without_clearance())
    assert k_switch == 350
    return chain, surface, plan, design


def numpy_switched(plan, ctl, k_switch):
    """The switched law in numpy with the native objects' own gains: u_k - K_k (x - x_k) before k_switch
    (IlqrResult's x, u, K), u0 - f_j - G_j (x - x0) with j = k - k_switch after (the controller's gain, feedforward)."""
    xs, us, Ks, N = plan.x, plan.u, plan.K, plan.horizon
    gains = {}

    def policy(x, t, k):
        if k < k_switch:
            j = min(max(k, 0), N - 1)
            return us[j] - Ks[j] @ (x - xs[j]), 0
        j = k - k_switch
        if j not in gains:
            gains[j] = (ctl.gain(j), ctl.feedforward(j))
        G, f = gains[j]
        return ctl.u0 - f - G @ (x - ctl.x0), 1

    return policy


def assert_runs_agree(a, b, rel, what):
    for name in SERIES:
        x, y = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(x, y, rtol=0, atol=rel * np.max(np.abs(y)), err_msg=f"{what}: {name}")
    for name in ("t", "step", "phase", "controller", "pulling"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=f"{what}: {name}")
    assert [e.step for e in a.events] == [e.step for e in b.events]


def test_the_native_switched_run_equals_the_same_law_called_from_python(laws):
    chain, surface, plan, design = laws
    ilqr, ctl = fl.IlqrPolicy(plan), fl.ConstrainedLqController(design)
    assert ilqr.uses_fixed_size and ctl.uses_fixed_size
    native = fl.SwitchedPolicy(ilqr, ctl, 350, second_offset=350)
    x0 = np.r_[START, np.zeros(3)]
    r = fl.simulate(chain, surface, x0, native)
    assert r.status == fl.SimStatus.Ok and len(r.events) == 1 and r.phase[-1] == 1
    np.testing.assert_array_equal(r.controller[:600], (np.arange(600) >= 350).astype(int))
    # The same objects through the Python-callable protocol: the same C++ arithmetic on the same states, so the
    # run is the same bit for bit (only who calls the law differs).
    called = fl.simulate(chain, surface, x0, lambda x, t, k: native(x, t, k))
    for name in SERIES + ("t", "controller", "phase"):
        np.testing.assert_array_equal(getattr(r, name), getattr(called, name), err_msg=name)
    # The law in numpy with the same gains: numpy's and Eigen's matrix-vector products round differently
    # (~1e-16 relative per torque), and the closed loop carries that round-off through 600 steps, the touchdown
    # and the impact: up to 2e-13 of each series' largest value measured (lambda), bounded at 1e-10. A wrong gain
    # index (k off by one) or a wrong switch step differs by > 1e-4.
    assert_runs_agree(r, fl.simulate(chain, surface, x0, numpy_switched(plan, ctl, 350)), 1e-10, "numpy")


def test_each_native_law_alone_equals_its_python_call(laws):
    chain, surface, plan, design = laws
    ilqr, ctl = fl.IlqrPolicy(plan), fl.ConstrainedLqController(design)
    s = fl.SimSettings()
    s.t_final = 0.2
    free = fl.simulate(chain, surface, np.r_[START, np.zeros(3)], ilqr, s)
    assert np.all(free.controller == 0)  # a native law alone: controller id 0, as a C++ policy returning a torque
    same = fl.simulate(chain, surface, np.r_[START, np.zeros(3)], lambda x, t, k: ilqr.feedback(x, k), s)
    np.testing.assert_array_equal(free.theta, same.theta)
    s.start_in_contact = True
    held = fl.simulate(chain, surface, np.r_[THETA0, np.zeros(3)], ctl, s)
    same = fl.simulate(chain, surface, np.r_[THETA0, np.zeros(3)], lambda x, t, k: ctl.compute(x, k), s)
    np.testing.assert_array_equal(held.lambda_, same.lambda_)
    assert held.lambda_[-1, 0] == pytest.approx(0.1, abs=0.02)  # it presses with about lambda_ref


def test_other_sizes_run_native_policies_on_the_run_time_sized_engine():
    """A 4-link finger: its IlqrPolicy holds the run-time-sized law and simulate() runs the run-time-sized engine,
    behind the same classes; the run equals the same law's Python call bit for bit (the same arithmetic)."""
    four = fl.Chain(fl.ChainParams.uniform(4))
    x0 = np.r_[np.full(4, 0.3), np.zeros(4)]
    plan = fl.Ilqr(four, fl.QuadraticCost.terminal_and_effort(np.r_[np.full(4, 0.5), np.zeros(4)], 1e-4), 1e-3,
                   100).solve(x0)
    ilqr = fl.IlqrPolicy(plan)
    assert not ilqr.uses_fixed_size
    far = fl.Constraint.line(np.array([1.0, 0.0]), 1.0)  # out of reach: free motion
    s = fl.SimSettings()
    s.t_final = 0.1
    native = fl.simulate(four, far, x0, fl.SwitchedPolicy(ilqr, lambda x, t, k: np.zeros(4), 60), s)
    called = fl.simulate(four, far, x0, lambda x, t, k: (ilqr.feedback(x, k) if k < 60 else np.zeros(4),
                                                         int(k >= 60)), s)
    np.testing.assert_array_equal(native.theta, called.theta)
    np.testing.assert_array_equal(native.controller, called.controller)


def test_a_python_part_in_a_switched_policy_and_the_delay(laws):
    chain, surface, plan, design = laws
    ilqr, ctl = fl.IlqrPolicy(plan), fl.ConstrainedLqController(design)
    x0 = np.r_[START, np.zeros(3)]
    native = fl.SwitchedPolicy(ilqr, ctl, 350, first_id=4, second_id=7, second_offset=350)
    mixed = fl.SwitchedPolicy(ilqr, lambda x, t, k: (ctl.compute(x, k), 99), 350, 4, 7, 350)
    a, b = fl.simulate(chain, surface, x0, native), fl.simulate(chain, surface, x0, mixed)
    np.testing.assert_array_equal(a.tau, b.tau)
    np.testing.assert_array_equal(a.controller[:600], np.where(np.arange(600) < 350, 4, 7))  # the part's 99 replaced
    np.testing.assert_array_equal(a.controller, b.controller)
    # A command delay of 5 steps on a native policy equals the delay on its Python call.
    d = fl.simulate(chain, surface, x0, native, delay_steps=5, initial_torque=np.zeros(3))
    e = fl.simulate(chain, surface, x0, lambda x, t, k: native(x, t, k), delay_steps=5, initial_torque=np.zeros(3))
    np.testing.assert_array_equal(d.tau, e.tau)
    np.testing.assert_array_equal(d.controller[:5], -1)


@pytest.mark.parametrize("part", ["simulate", "laws"])
def test_the_fixed_size_engine_matches_the_run_time_sized_one(laws, part):
    # "simulate": the same fixed-size laws on the run-time-sized simulator (engine="dynamic": the laws convert the
    # state); "laws": the laws themselves run-time-sized (the contact design on that engine, both policies), which
    # makes simulate() pick the run-time-sized engine too. The plan is the one solve's for both: two engines' iLQR
    # solves stop at iterates ~1e-8 apart (the convergence tolerance, not round-off). Only the order of
    # floating-point operations inside Eigen's fixed- and run-time-sized kernels differs. "simulate": the two
    # simulators' round-off through 600 steps and the impact, up to 6e-13 relative measured (tau), bounded at 1e-11
    # (as test_sim's engine comparison). "laws": the contact gains differ by up to 2.3e-9 relative (the design's
    # round-off times cond(T) ~2.4e7, next test), the torques by up to 1.0e-8 of their largest value near the
    # horizon's end (measured), bounded at 5e-8. A wrong gain index or switch step differs by > 1e-4.
    chain, surface, plan, design = laws
    x0 = np.r_[START, np.zeros(3)]
    fixed = fl.simulate(chain, surface, x0, fl.SwitchedPolicy(fl.IlqrPolicy(plan), fl.ConstrainedLqController(design),
                                                              350, second_offset=350))
    if part == "simulate":
        policy, engine = fl.SwitchedPolicy(fl.IlqrPolicy(plan), fl.ConstrainedLqController(design), 350,
                                           second_offset=350), "dynamic"
    else:
        lin = design.linearisation
        design_x = fl.design_constrained_lq(chain, surface, lin.theta_given, lin.lambda0, design.settings,
                                            engine="dynamic")
        ilqr, ctl = fl.IlqrPolicy(plan, engine="dynamic"), fl.ConstrainedLqController(design_x, engine="dynamic")
        assert not ilqr.uses_fixed_size and not ctl.uses_fixed_size
        policy, engine = fl.SwitchedPolicy(ilqr, ctl, 350, second_offset=350), "auto"
    tolerance = 1e-11 if part == "simulate" else 5e-8
    assert_runs_agree(fixed, fl.simulate(chain, surface, x0, policy, engine=engine), tolerance, part)


def test_the_design_and_controller_on_the_fixed_size_engine_match_the_run_time_sized_ones(laws):
    chain, surface, _, fixed = laws
    lq = fixed.settings
    theta0, lambda0 = fixed.linearisation.theta_given, fixed.linearisation.lambda0
    dyn = fl.design_constrained_lq(chain, surface, theta0, lambda0, lq, engine="dynamic")
    # The linearisation is the only part with compile-time sizes (the realisation, the Riccati sweep and the DARE
    # are run-time-sized code for both): its matrices agree but for round-off in C (4e-16 relative, measured;
    # bounded at 1e-13). The realisation inverts T (condition 2.4e7 unequilibrated, T_condition), which turns that
    # into up to 2.3e-9 relative in the 250 steps' gains (measured); bounded at 1e-8 (cond(T) x 4e-16 ~ 1e-8).
    # The basis-independent quantities are compared (V2's signs may differ).
    lin_f, lin_d = fixed.linearisation, dyn.linearisation
    for name in ("x0", "lambda0", "u0", "J_Phi", "A", "B", "C", "D", "phi"):
        a, b = getattr(lin_f, name), getattr(lin_d, name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * max(1.0, np.max(np.abs(b))), err_msg=name)
    assert lin_f.projected == lin_d.projected and lin_f.jacobian_rank == lin_d.jacobian_rank
    assert fixed.horizon == dyn.horizon == 250 and fixed.reduced_dim == dyn.reduced_dim
    assert fixed.steady_state.status == dyn.steady_state.status
    assert fixed.loop_spectral_radius == pytest.approx(dyn.loop_spectral_radius, rel=1e-8)
    cf, cd = fl.ConstrainedLqController(fixed), fl.ConstrainedLqController(dyn, engine="dynamic")
    assert cf.uses_fixed_size and not cd.uses_fixed_size
    assert fl.ConstrainedLqController(dyn).uses_fixed_size  # the controller picks its engine by the design's sizes
    x = np.r_[THETA0 + 0.01, 0.1, -0.2, 0.05]
    for k in (0, 100, 240, 249, 250, 1000):  # 250, 1000: the steady-state law after the horizon
        scale = np.max(np.abs(cd.gain(k)))
        np.testing.assert_allclose(fixed.full_state_gain(min(k, 249)), dyn.full_state_gain(min(k, 249)), rtol=0,
                                   atol=1e-8 * np.max(np.abs(dyn.full_state_gain(min(k, 249)))))
        np.testing.assert_allclose(cf.gain(k), cd.gain(k), rtol=0, atol=1e-8 * scale)
        u = cd.compute(x, k)
        np.testing.assert_allclose(cf.compute(x, k), u, rtol=0, atol=1e-8 * np.max(np.abs(u)))
        np.testing.assert_allclose(cf(x, 0.0, k), u, rtol=0, atol=1e-8 * np.max(np.abs(u)))
    # The fixed-size controller is the run-time-sized one of the same design exactly (the same numbers, copied).
    same = fl.ConstrainedLqController(fixed, engine="dynamic")
    np.testing.assert_array_equal(cf.gain(3), same.gain(3))
    # Other sizes (m = 2, the pinned fingertip) run the run-time-sized engine, behind the same classes.
    pinned = fl.Constraint.pinned(chain.fingertip(THETA0))
    d2 = fl.design_constrained_lq(chain, pinned, THETA0, np.zeros(2), fl.ConstrainedLqSettings.paper(3, 2))
    assert not fl.ConstrainedLqController(d2).uses_fixed_size
    with pytest.raises(fl.InvalidArgument, match="engine must be 'auto' or 'dynamic'") as e:
        fl.design_constrained_lq(chain, surface, theta0, lambda0, lq, engine="fast")
    assert e.value.field == "engine"


def test_the_switched_native_run_reproduces_run_task():
    """run_task's series (the paper's task without the clearance penalty, which Python's Ilqr lacks) from the native
    switched policy built from Python as cpp/src/task/ builds it."""
    cfg = paper_without_clearance()
    res = fl.run_task(cfg)
    chain, surface, x0, plan, design, k_switch, s = task_laws(cfg)
    policy = fl.SwitchedPolicy(fl.IlqrPolicy(plan), fl.ConstrainedLqController(design), k_switch, 0, 1, k_switch)
    r = fl.simulate(chain, surface, x0, policy, s)
    series = res.series
    col = res.columns.index
    grid = series[:, col("t_s")] == series[:, col("step")] * cfg.dt  # the control instants (not the event rows)
    assert grid.sum() == s.steps + 1
    rows = series[grid]
    # The same engine (fixed-size, compiled once in the library), the same laws and the same inputs as run_task's
    # n = 3 path: the same arithmetic in the same order, so the series are equal bit for bit (measured).
    for pattern, arr in (("theta%d_rad", r.theta), ("thetadot%d_rad_s", r.thetadot), ("tau%d_Nm", r.tau)):
        for j in range(3):
            np.testing.assert_array_equal(arr[:, j], rows[:, col(pattern % (j + 1))], err_msg=pattern % (j + 1))
    for name, arr in (("lambda_N", r.lambda_[:, 0]), ("phi_m", r.phi[:, 0]), ("tip_x_m", r.tip[:, 0]),
                      ("force_x_N", r.force[:, 0]), ("controller", r.controller), ("phase", r.phase)):
        np.testing.assert_array_equal(arr, rows[:, col(name)], err_msg=name)
    assert r.contact_time == res.summary["simulation"]["contact_time_s"]


def test_wrong_sized_or_mismatched_policies_raise_invalid_argument_naming_the_policy(laws):
    chain, surface, plan, design = laws
    ilqr, ctl = fl.IlqrPolicy(plan), fl.ConstrainedLqController(design)
    four = fl.Chain(fl.ChainParams.uniform(4))
    with pytest.raises(fl.InvalidArgument, match="policy is an IlqrPolicy for n = 3 joints, the chain has 4") as e:
        fl.simulate(four, surface, np.zeros(8), ilqr)
    assert e.value.field == "policy" and isinstance(e.value, ValueError)
    pinned = fl.Constraint.pinned(chain.fingertip(THETA0))
    with pytest.raises(fl.InvalidArgument, match="policy.second is a ConstrainedLqController for n = 3 joints on "
                                                 "m = 1 constraints, the chain has 3 joints and the surface 2") as e:
        fl.simulate(chain, pinned, np.r_[THETA0, np.zeros(3)], fl.SwitchedPolicy(ilqr, ctl, 1))
    assert e.value.field == "policy"
    with pytest.raises(fl.InvalidArgument, match="k_switch must be >= 0") as e:
        fl.SwitchedPolicy(ilqr, ctl, -1)
    assert e.value.field == "k_switch"
    with pytest.raises(fl.InvalidArgument, match="second_offset must be >= 0") as e:
        fl.SwitchedPolicy(ilqr, ctl, 1, second_offset=-2)
    assert e.value.field == "second_offset"
    with pytest.raises(fl.InvalidArgument, match="first must be an IlqrPolicy, a ConstrainedLqController or a "
                                                 "Python callable, not a SwitchedPolicy") as e:
        fl.SwitchedPolicy(fl.SwitchedPolicy(ilqr, ctl, 1), ctl, 2)
    assert e.value.field == "first"
    plan4 = fl.Ilqr(four, fl.QuadraticCost.terminal_and_effort(np.zeros(8), 1e-4), 1e-3, 5).solve(np.full(8, 0.1))
    with pytest.raises(fl.InvalidArgument, match="second is for n = 3 joints, first for n = 4") as e:
        fl.SwitchedPolicy(fl.IlqrPolicy(plan4), ctl, 1)
    assert e.value.field == "second"
    with pytest.raises(TypeError):
        fl.SwitchedPolicy(ilqr, "not a policy", 1)
    with pytest.raises(fl.InvalidArgument, match="IlqrPolicy: x must have size 6, got 5"):
        ilqr(np.zeros(5), 0.0, 0)


def test_a_native_policy_runs_without_the_gil(laws):
    """simulate() with a native policy releases the GIL: two threads run two simulations at once and get the
    single-threaded result each (their own trajectories, the shared policy read-only)."""
    chain, surface, plan, design = laws
    policy = fl.SwitchedPolicy(fl.IlqrPolicy(plan), fl.ConstrainedLqController(design), 350, second_offset=350)
    x0 = np.r_[START, np.zeros(3)]
    ref = fl.simulate(chain, surface, x0, policy)
    out = [None, None]

    def work(i):
        out[i] = fl.simulate(chain, surface, x0, policy)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in out:
        np.testing.assert_array_equal(r.theta, ref.theta)
