"""The hybrid simulator from Python: a Python callable as the policy, numpy arrays out; event
location against a closed form, the impact law against a dense KKT solve, the constraint held in
contact, unilateral liftoff, determinism, and bad input as ValueError naming the field."""
import numpy as np
import pytest

import finger_lq as fl

DEG = np.pi / 180
THETA0 = np.array([60 * DEG, 30 * DEG, np.arccos(-0.6) - 90 * DEG])  # on x = 0 (docs/reference_problem.md)
START = np.array([78.41, 28.04, 28.09]) * DEG  # 4 cm from the surface


def paper():
    return fl.Chain(fl.ChainParams.paper()), fl.Constraint.paper_surface()


def pd_press(chain, surface, k_switch=350):
    """PD to theta0; from k_switch on, plus the force-production torque J_Phi(theta0)^T 0.1 N."""
    u0 = fl.constraint_jacobian(chain, surface, THETA0).T @ np.array([0.1])

    def policy(x, t, k):
        tau = 0.05 * (THETA0 - x[:3]) - 0.004 * x[3:]
        return (tau + u0, 1) if k >= k_switch else (tau, 0)

    return policy


def test_arrays_have_one_row_per_control_instant_and_record_the_controller():
    chain, surface = paper()
    r = fl.simulate(chain, surface, np.r_[START, np.zeros(3)], pd_press(chain, surface, k_switch=100))
    assert r.status == fl.SimStatus.Ok
    K = fl.SimSettings().steps
    assert r.t.shape == (K + 1,) and r.theta.shape == (K + 1, 3) and r.lambda_.shape == (K + 1, 1)
    assert r.tip.shape == (K + 1, 2) and r.force.shape == (K + 1, 2)
    np.testing.assert_array_equal(r.t, np.arange(K + 1) * 1e-3)  # t_k = k dt, computed as k * dt
    np.testing.assert_array_equal(r.controller[:K], (np.arange(K) >= 100).astype(int))
    # The fingertip position is the chain's kinematics of the recorded posture.
    np.testing.assert_allclose(r.tip[-1], chain.fingertip(r.theta[-1]), rtol=0, atol=1e-15)


def test_contact_time_of_a_constant_velocity_link_matches_the_closed_form():
    # One link rotating freely at constant rate w reaches x = c at cos(theta0 + w t) = c / l:
    # RK4 is exact for thetaddot = 0, so the located time is within the event tolerance.
    l, c, w, th0 = 0.1, -0.05, -2.0, 0.9 * np.pi
    link = fl.Chain(fl.ChainParams.point_masses(np.array([l]), np.array([0.1])))
    line = fl.Constraint.line(np.array([1.0, 0.0]), c)
    s = fl.SimSettings()
    s.t_final = 0.5
    r = fl.simulate(link, line, np.array([th0, w]), lambda x, t, k: np.zeros(1), s)
    t_exact = (np.arccos(c / l) - th0) / w
    (e,) = r.events
    assert e.kind == fl.EventKind.Touchdown
    # Upper end of a bracket no wider than 1e-9 s; 1e-15 s of round-off in t and arccos.
    assert t_exact - 1e-15 <= e.t <= t_exact + s.event_tolerance + 1e-15
    assert r.contact_time == e.t
    assert e.impulse[0] > 0 and abs(e.after.thetadot[0]) < 1e-15  # a single link stops


def test_impact_matches_a_dense_kkt_solve():
    chain, surface = paper()
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, qd = rng.uniform(-1.5, 1.5, 3), rng.uniform(-3, 3, 3)
        for e in (0.0, 0.5):
            qd_plus, P, loss = fl.apply_impact(chain, surface, q, qd, e)
            M, J = chain.mass_matrix(q), fl.constraint_jacobian(chain, surface, q)
            K = np.block([[M, J.T], [J, np.zeros((1, 1))]])
            sol = np.linalg.solve(K, np.r_[M @ qd, -e * J @ qd])
            # KKT condition number ~1e2: 1e-10 relative is round-off with margin.
            np.testing.assert_allclose(qd_plus, sol[:3], rtol=1e-10, atol=1e-12)
            np.testing.assert_allclose(P, sol[3:], rtol=1e-10)
            assert (J @ qd_plus)[0] == pytest.approx(-e * (J @ qd)[0], abs=1e-12 * np.linalg.norm(J) * np.linalg.norm(qd))
            T = lambda v: 0.5 * v @ M @ v  # noqa: E731
            assert T(qd) - T(qd_plus) == pytest.approx(loss, rel=1e-10, abs=1e-15)


def test_phi_stays_at_zero_in_contact_and_the_finger_presses():
    chain, surface = paper()
    r = fl.simulate(chain, surface, np.r_[START, np.zeros(3)], pd_press(chain, surface))
    contact = r.phase == 1
    assert contact.sum() > 50
    # The projection after every contact substep holds |Phi| below projection_tolerance (1e-13 m).
    assert np.max(np.abs(r.phi[contact])) <= 1e-13
    assert r.lambda_[-1, 0] > 0 and r.pulling_samples == 0
    np.testing.assert_array_equal(r.force[:, 0], r.lambda_[:, 0])  # f = (dPhi/dp)^T lambda, dPhi/dp = (1, 0)
    (e,) = r.events
    assert abs(e.phidot_after[0]) <= 1e-12 * e.phidot_before[0]  # plastic: the normal velocity removed


def test_unilateral_contact_lifts_off_when_pulled_and_bilateral_flags_it():
    chain, surface = paper()
    J0 = fl.constraint_jacobian(chain, surface, THETA0).T @ np.array([1.0])

    def pull_after_50ms(x, t, k):
        return J0 * (0.05 if t < 0.05 else -0.05) - 0.004 * x[3:]

    s = fl.SimSettings()
    s.start_in_contact = True
    s.t_final = 0.2
    bi = fl.simulate(chain, surface, np.r_[THETA0, np.zeros(3)], pull_after_50ms, s)
    assert bi.events == [] and bi.pulling_samples > 0
    np.testing.assert_array_equal(bi.pulling, (bi.lambda_[:, 0] < 0) & (bi.phase == 1))
    assert bi.first_pull_time == pytest.approx(0.05, abs=1e-12)
    s.contact_model = fl.ContactModel.Unilateral
    uni = fl.simulate(chain, surface, np.r_[THETA0, np.zeros(3)], pull_after_50ms, s)
    (lift,) = [e for e in uni.events if e.kind == fl.EventKind.Liftoff]
    assert lift.t == pytest.approx(0.05, abs=1e-12)  # the torque turns at the 50 ms control instant
    assert uni.pulling_samples == 0 and uni.phase[-1] == 0 and uni.phi[-1, 0] < 0


def test_same_inputs_give_bit_identical_arrays():
    chain, surface = paper()
    a = fl.simulate(chain, surface, np.r_[START, np.zeros(3)], pd_press(chain, surface))
    b = fl.simulate(chain, surface, np.r_[START, np.zeros(3)], pd_press(chain, surface))
    for name in ("t", "theta", "thetadot", "tau", "lambda_", "tip", "phi", "force", "phase", "controller"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


def test_bad_input_is_a_value_error_naming_the_field():
    chain, surface = paper()
    x0 = np.r_[START, np.zeros(3)]
    zero = lambda x, t, k: np.zeros(3)  # noqa: E731
    for field, value in (("dt", 0.0), ("substeps", 0), ("t_final", -1.0), ("restitution", 2.0), ("event_tolerance", 0.0)):
        s = fl.SimSettings()
        setattr(s, field, value)
        with pytest.raises(ValueError, match=field):
            fl.simulate(chain, surface, x0, zero, s)
    with pytest.raises(ValueError, match="x0"):
        fl.simulate(chain, surface, np.zeros(5), zero)
    with pytest.raises(ValueError, match="through the surface"):
        fl.simulate(chain, surface, np.r_[THETA0 - np.array([0.1, 0, 0]), np.zeros(3)], zero)
    with pytest.raises(ValueError, match="policy torque must have size 3"):
        fl.simulate(chain, surface, x0, lambda x, t, k: np.zeros(2))


def test_a_policy_exception_propagates_and_nan_torque_is_a_status():
    chain, surface = paper()
    x0 = np.r_[START, np.zeros(3)]

    def boom(x, t, k):
        raise KeyError("from the policy")

    with pytest.raises(KeyError, match="from the policy"):
        fl.simulate(chain, surface, x0, boom)
    r = fl.simulate(chain, surface, x0, lambda x, t, k: np.full(3, np.nan) if k == 5 else np.zeros(3))
    assert r.status == fl.SimStatus.NonFiniteTorque and r.steps_completed == 5
    assert np.isnan(r.theta[6:]).all()


@pytest.mark.parametrize("model", [fl.ContactModel.Bilateral, fl.ContactModel.Unilateral])
def test_the_fixed_size_engine_matches_the_run_time_sized_one(model):
    # A 3-link chain on one surface runs HybridSimulator<3, 1>; engine="dynamic" forces the
    # run-time-sized one. Both integrate the same equations with the same substeps and event
    # search; only the order of floating-point operations inside Eigen's fixed- and run-time-sized
    # kernels differs, so the arrays agree to accumulated round-off: ~1e-14 relative after 600 steps
    # of 10 RK4 substeps (measured), bounded at 1e-11 here. A wrong substep, torque hold or event
    # time would differ by >= 1e-6.
    chain, surface = paper()
    s = fl.SimSettings()
    s.contact_model = model
    x0 = np.r_[START, np.zeros(3)]
    fixed = fl.simulate(chain, surface, x0, pd_press(chain, surface), s)
    dyn = fl.simulate(chain, surface, x0, pd_press(chain, surface), s, engine="dynamic")
    for name in ("theta", "thetadot", "tau", "lambda_", "tip", "tip_velocity", "phi", "phidot", "force"):
        a, b = getattr(fixed, name), getattr(dyn, name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-11 * np.max(np.abs(b)), err_msg=name)
    for name in ("t", "step", "phase", "controller", "pulling"):
        np.testing.assert_array_equal(getattr(fixed, name), getattr(dyn, name), err_msg=name)
    assert len(fixed.events) == len(dyn.events) == 1
    (ef,), (ed,) = fixed.events, dyn.events
    assert ef.kind == ed.kind and ef.step == ed.step
    # The event time is the end of a bisection bracket <= event_tolerance (1e-9 s) wide; both
    # engines evaluate Phi to round-off alike, so the brackets coincide except at a round-off tie.
    assert ef.t == pytest.approx(ed.t, abs=s.event_tolerance)
    np.testing.assert_allclose(ef.impulse, ed.impulse, rtol=1e-9)
    np.testing.assert_allclose(ef.after.thetadot, ed.after.thetadot, rtol=0, atol=1e-9 * np.max(np.abs(ed.after.thetadot)))
    assert fixed.status == dyn.status and fixed.steps_completed == dyn.steps_completed


def test_other_sizes_run_the_run_time_sized_engine_and_the_engine_is_checked():
    chain, _ = paper()
    zero = lambda x, t, k: np.zeros(3)  # noqa: E731
    s = fl.SimSettings()
    s.t_final = 0.01
    # m = 2 (the fingertip pinned) has no fixed-size instantiation: the run-time-sized engine runs it.
    pinned = fl.Constraint.pinned(chain.fingertip(THETA0))
    s.start_in_contact = True
    r = fl.simulate(chain, pinned, np.r_[THETA0, np.zeros(3)], zero, s)
    assert r.status == fl.SimStatus.Ok and r.lambda_.shape == (11, 2)
    with pytest.raises(ValueError, match="engine must be 'auto' or 'dynamic', got 'fast'"):
        fl.simulate(chain, fl.Constraint.paper_surface(), np.r_[START, np.zeros(3)], zero, s, engine="fast")
