"""A transport delay on the command from Python (issue 18, item 4): simulate(delay_steps=d) applies the
policy's command of step k - d at step k, and the designed contact loop's spectral radius under a delay
against numpy's own eigenvalues of the delayed loop."""
import numpy as np
import pytest

import finger_lq as fl

DEG = np.pi / 180
THETA0 = np.array([60 * DEG, 30 * DEG, np.arccos(-0.6) - 90 * DEG])
START = np.array([78.41, 28.04, 28.09]) * DEG


def pd(x, t, k):
    return 0.05 * (THETA0 - x[:3]) - 0.004 * x[3:]


@pytest.mark.parametrize("engine", ["auto", "dynamic"])
@pytest.mark.parametrize("d", [1, 20])
def test_the_command_of_step_k_minus_d_acts_at_step_k(engine, d):
    chain, surface = fl.Chain(), fl.Constraint.paper_surface()
    s = fl.SimSettings()
    s.t_final = 0.2
    initial = np.array([0.01, -0.02, 0.005])
    r = fl.simulate(chain, surface, np.r_[START, np.zeros(3)], pd, s, engine=engine, delay_steps=d,
                    initial_torque=initial)
    K = s.steps
    # Until the first command arrives: the initial torque, controller id -1.
    np.testing.assert_array_equal(r.tau[:d], np.tile(initial, (d, 1)))
    np.testing.assert_array_equal(r.controller[:d], -np.ones(d, dtype=int))
    # Then the policy's command computed from the state recorded d steps earlier: the same numbers in,
    # the same arithmetic, so bit for bit.
    expected = np.array([pd(np.r_[r.theta[k - d], r.thetadot[k - d]], 0, 0) for k in range(d, K)])
    np.testing.assert_array_equal(r.tau[d:K], expected)
    np.testing.assert_array_equal(r.controller[d:K], np.zeros(K - d, dtype=int))


def test_bad_delay_input_is_a_value_error_naming_the_field():
    chain, surface = fl.Chain(), fl.Constraint.paper_surface()
    x0 = np.r_[START, np.zeros(3)]
    with pytest.raises(fl.InvalidArgument, match="delay_steps must be >= 0") as e:
        fl.simulate(chain, surface, x0, pd, delay_steps=-1)
    assert e.value.field == "delay_steps"
    with pytest.raises(fl.InvalidArgument, match="initial_torque") as e:
        fl.simulate(chain, surface, x0, pd, delay_steps=2, initial_torque=np.zeros(2))
    assert e.value.field == "initial_torque"
    with pytest.raises(fl.InvalidArgument, match="Kx"):
        fl.delayed_loop_matrix(np.eye(2), np.ones((2, 1)), np.ones((2, 2)), 1)


def test_the_designed_loop_under_a_delay_against_numpy_eigenvalues():
    s = fl.ConstrainedLqSettings.paper(3, 1, 1e-3, 250)
    s.lambda_ref = np.array([0.1])
    design = fl.design_constrained_lq(fl.Chain(), fl.Constraint.paper_surface(), THETA0, np.array([0.1]), s)
    assert design.delayed_loop_spectral_radius(0) == design.loop_spectral_radius
    # The delayed loop's matrix by hand from its definition, z = (xbar, u_{k-1}, ..., u_{k-d}), and LAPACK's
    # eigenvalues of it (numpy) against Eigen's: the spectral radius of a well-separated, non-defective
    # spectrum agrees to round-off times its condition; 1e-9 leaves room for the d n repeated-looking shift
    # eigenvalues of the larger matrices.
    nr, n = design.reduced_dim, 3
    rng = np.random.default_rng(3)
    A, B, Kx = rng.uniform(-0.6, 0.6, (nr, nr)), rng.uniform(-0.3, 0.3, (nr, n)), rng.uniform(-1, 1, (n, nr))
    for d in (0, 1, 4):
        Z = np.zeros((nr + d * n, nr + d * n))
        if d == 0:
            Z = A - B @ Kx
        else:
            Z[:nr, :nr] = A
            Z[:nr, nr + (d - 1) * n:] = B
            Z[nr:nr + n, :nr] = -Kx
            for j in range(1, d):
                Z[nr + j * n:nr + (j + 1) * n, nr + (j - 1) * n:nr + j * n] = np.eye(n)
        # Copies of A, B, -Kx and identities, except A - B Kx for d = 0: a 3-term dot product per entry of
        # O(1) terms, whose summation order may differ (a few ulps: 1e-15).
        np.testing.assert_allclose(fl.delayed_loop_matrix(A, B, Kx, d), Z, rtol=0, atol=1e-15 if d == 0 else 0)
        rho = np.max(np.abs(np.linalg.eigvals(Z)))
        assert fl.delayed_loop_spectral_radius(A, B, Kx, d) == pytest.approx(rho, rel=1e-9)
    # The paper's designed loop: stable without delay, and its scanned margin is where rho first reaches 1.
    margin = design.delay_margin_steps(100)
    assert 0 <= margin < 100
    assert design.delayed_loop_spectral_radius(margin) < 1 <= design.delayed_loop_spectral_radius(margin + 1)


def test_the_task_key_round_trips_and_a_bad_delay_names_it():
    c = fl.TaskConfig.paper()
    assert c.actuator_delay == 0
    c.actuator_delay = 0.004
    text = c.to_yaml()
    assert "actuator:\n  delay: 0.004\n" in text
    assert fl.load_task_yaml(text).actuator_delay == 0.004
    c.actuator_delay = 0.0045  # not a whole number of dt = 1 ms
    with pytest.raises(fl.InvalidArgument, match="actuator.delay must be a whole number of timing.dt") as e:
        fl.run_task(c)
    assert e.value.field == "actuator.delay"
