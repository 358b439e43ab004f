"""Theorem 2 for the finger with a torque lag from Python (issue 18): design_lagged_constrained_lq, its linearisation
against the block form docs/actuator_lag.md derives from the chain's own eqs. 19-20, its controller against the
design's eq. 24, the task's contact law rebuilt from Python (the commands of run_task's series), and bad input."""
import numpy as np
import pytest

import finger_lq as fl

T = 0.04  # s: the lag the task's T = 40 ms case uses


def _paper_design(terminal=None, horizon=250):
    """The paper task's lagged contact design as run_task makes it (eq. 54's weights, the force reference, the
    horizon from t_switch to t_final), returned with the chain, the surface and the settings."""
    cfg = fl.TaskConfig.paper()
    _, _, _, theta0 = cfg.__getstate__()  # the angles in radians as the task holds them
    chain, surface = fl.Chain(cfg.chain), fl.Constraint.line(cfg.surface_normal, cfg.surface_offset)
    lq = fl.ConstrainedLqSettings.paper(3, 1, cfg.dt, horizon)
    lq.P, lq.R, lq.Qf = cfg.dt * cfg.contact_r1 * np.eye(1), cfg.dt * cfg.contact_r2 * np.eye(3), cfg.contact_qf * np.eye(6)
    lq.discretisation, lq.lambda_ref = cfg.contact_discretisation, np.array([cfg.lambda_ref])
    terminal = fl.LaggedTerminalWeights.at_rest() if terminal is None else terminal
    design = fl.design_lagged_constrained_lq(chain, surface, theta0, np.array([cfg.lambda0]), fl.ActuatorParams.lag(T),
                                             lq, terminal)
    return cfg, chain, surface, theta0, lq, design


def test_the_linearisation_is_the_chains_with_the_lag_appended():
    # docs/actuator_lag.md: A_z = [[A, B], [0, (1 - dt/T) I]], B_z = [0; (dt/T) I], C_z = [C; 0], D_z = [D, 0], with
    # (A, B, C, D) the chain's eqs. 19-20 at the same point (linearise_dae, called here on its own). The blocks are
    # copies of the same doubles and dt/T one division, so they agree to round-off of O(1) entries (1e-15).
    cfg, chain, surface, theta0, _, design = _paper_design()
    lin = design.linearisation
    base = fl.linearise_dae(chain, surface, theta0, np.array([cfg.lambda0]))
    n, dt = 3, cfg.dt
    A = np.block([[base.A, base.B], [np.zeros((n, 2 * n)), (1 - dt / T) * np.eye(n)]])
    B = np.vstack([np.zeros((2 * n, n)), dt / T * np.eye(n)])
    C = np.vstack([base.C, np.zeros((n, 1))])
    D = np.hstack([base.D, np.zeros((1, n))])
    for got, want in ((lin.A, A), (lin.B, B), (lin.C, C), (lin.D, D)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    # The equilibrium: z0 = (theta0, 0, tau0) with tau0 = u0, the torque that holds lambda0 at rest.
    np.testing.assert_allclose(lin.x0, np.r_[theta0, np.zeros(n), base.u0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(lin.u0, base.u0, rtol=0, atol=1e-15)
    # The lag's relative degree: the command reaches the constraint one step later (r = 3), the multiplier as before.
    assert design.realisation.reduced_dim == design.reduced_dim == 3 * n - 2 * 1
    assert design.terminal.torque == 1 and design.terminal.force == 1
    np.testing.assert_array_equal(design.P_last, np.eye(1))


def test_the_controller_is_the_designs_eq_24():
    # The controller folds Kx_k V2^T onto z once; design.control applies Kx_k to V2^T (z - z0). The two orders of
    # the same products differ by round-off: gains ~1 N m per unit state times states ~1 (1e-12 absolute).
    _, _, _, _, _, design = _paper_design()
    ctl = fl.LaggedConstrainedLqController(design)
    assert ctl.horizon == design.horizon == 250
    rng = np.random.default_rng(3)
    for k in (0, 1, 124, 249):
        z = design.linearisation.x0 + rng.normal(0, 1e-2, 9)
        np.testing.assert_allclose(ctl.compute(z, k), design.control(z, k), rtol=0, atol=1e-12)
        np.testing.assert_allclose(ctl.gain(k), design.full_state_gain(k), rtol=0, atol=1e-12)
        u = ctl.compute(z, k)
        np.testing.assert_allclose(ctl.predicted_lambda(z, u), design.predicted_lambda(z, u), rtol=0, atol=1e-12)


def test_the_tasks_lagged_contact_law_is_rebuilt_from_python():
    # run_task with actuator.time_constant = 40 ms runs this design's law from t_switch (step 350) on the measured
    # z = (theta, thetadot, tau): every contact-phase command in its series (u columns, at the control instants;
    # the touchdown's event rows hold the step's command at another time, the last row is t_final) is the
    # controller's at the row's z. The task runs the fixed-size (3, 1) design, Python the run-time-sized one; their
    # realisations take different routes through the SVD and agree to cond(T) eps = 2.4e7 * 2.2e-16 relative (as
    # the unlagged designs, test_native_policy.py), so the commands (<= 0.24 N m) to 1e-9 N m (5.8e-13 measured).
    cfg, _, _, _, _, design = _paper_design()
    cfg.actuator_time_constant = T
    r = fl.run_task(cfg)
    assert r.ok
    ctl = fl.LaggedConstrainedLqController(design)
    cols = {c: i for i, c in enumerate(r.columns)}
    z_cols = [cols[c] for c in ("theta1_rad", "theta2_rad", "theta3_rad", "thetadot1_rad_s", "thetadot2_rad_s",
                                "thetadot3_rad_s", "tau1_Nm", "tau2_Nm", "tau3_Nm")]
    u_cols = [cols[c] for c in ("u1_Nm", "u2_Nm", "u3_Nm")]
    k_switch, steps = (int(round(t / cfg.dt)) for t in (cfg.t_switch, cfg.t_final))
    checked = 0
    for row in r.series:
        k = int(row[cols["step"]])
        if k < k_switch or k >= steps or abs(row[cols["t_s"]] - k * cfg.dt) > 1e-9:
            continue
        np.testing.assert_allclose(row[u_cols], ctl.compute(row[z_cols], k - k_switch), rtol=0, atol=1e-9)
        checked += 1
    assert checked == steps - k_switch


def test_bad_input_names_the_field():
    cfg, chain, surface, theta0, lq, _ = _paper_design()
    with pytest.raises(fl.InvalidArgument) as e:
        fl.design_lagged_constrained_lq(chain, surface, theta0[:2], np.array([0.1]), fl.ActuatorParams.lag(T), lq)
    assert e.value.field == "theta0"
    with pytest.raises(fl.InvalidArgument) as e:  # T = 0 is the paper's model: design_constrained_lq
        fl.design_lagged_constrained_lq(chain, surface, theta0, np.array([0.1]), fl.ActuatorParams.direct(), lq)
    assert e.value.field == "time_constant"
    with pytest.raises(fl.InvalidArgument) as e:
        fl.LaggedTerminalWeights(-1.0, 0.0).validate()
    assert e.value.field == "terminal.torque"
    with pytest.raises(fl.InvalidArgument):
        fl.LaggedConstrainedLqController(_paper_design()[-1]).compute(np.zeros(6), 0)


def test_the_classes_print_readably():
    assert repr(fl.ActuatorParams.lag(0.04)) == "ActuatorParams(time_constant=0.04, delay_steps=0)"
    assert repr(fl.LaggedTerminalWeights.at_rest()) == "LaggedTerminalWeights(torque=1, force=1)"
    design = _paper_design()[-1]
    assert repr(design).startswith("LaggedConstrainedLqDesign(horizon=250, reduced_dim=7")
    assert repr(fl.LaggedConstrainedLqController(design)).startswith("LaggedConstrainedLqController(horizon=250")
