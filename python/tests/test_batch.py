"""Batched model evaluation (Chain.*_batch, free_dynamics_batch): row k of each batched result against the
per-state call at row k, the shapes, and the errors for wrong input.

Equality is exact (assert_array_equal, no tolerance): each row goes through the very code of the per-state
call (the same C++ function on the same doubles), so any difference is a bug, not round-off."""
import numpy as np
import pytest

import finger_lq as fl

RNG = np.random.default_rng(17)
K = 40


def _chain(n):
    if n == 3:
        return fl.Chain(fl.ChainParams.paper())
    p = fl.ChainParams.uniform(n)
    p.gravity = np.array([0.0, -9.81])  # exercises G in F
    return fl.Chain(p)


def _states(n, k=K):
    return np.column_stack([RNG.uniform(-np.pi, np.pi, (k, n)), RNG.uniform(-5.0, 5.0, (k, n))])


@pytest.mark.parametrize("n", [2, 3, 5])
def test_posture_quantities_equal_the_per_state_calls(n):
    chain, x = _chain(n), _states(n)
    M, J, p = chain.mass_matrix_batch(x), chain.jacobian_batch(x), chain.fingertip_batch(x)
    assert M.shape == (K, n, n) and J.shape == (K, 2, n) and p.shape == (K, 2)
    for k in range(K):
        theta = x[k, :n]
        np.testing.assert_array_equal(M[k], chain.mass_matrix(theta))
        np.testing.assert_array_equal(J[k], chain.jacobian(theta))
        np.testing.assert_array_equal(p[k], chain.fingertip(theta))


@pytest.mark.parametrize("n", [2, 3, 5])
def test_coriolis_equals_the_per_state_call(n):
    chain, x = _chain(n), _states(n)
    C = chain.coriolis_batch(x)
    assert C.shape == (K, n)
    for k in range(K):
        np.testing.assert_array_equal(C[k], chain.coriolis(x[k, :n], x[k, n:]))


@pytest.mark.parametrize("n", [2, 3, 5])
@pytest.mark.parametrize("jacobians", [False, True])
def test_free_dynamics_equals_the_per_state_call(n, jacobians):
    chain, x = _chain(n), _states(n)
    u = RNG.uniform(-0.5, 0.5, (K, n))
    xdot, Fx, Fu = fl.free_dynamics_batch(chain, x, u, jacobians=jacobians)
    assert xdot.shape == (K, 2 * n)
    if jacobians:
        assert Fx.shape == (K, 2 * n, 2 * n) and Fu.shape == (K, 2 * n, n)
    else:
        assert Fx is None and Fu is None
    for k in range(K):
        one, fx, fu = fl.free_dynamics(chain, x[k], u[k], jacobians=jacobians)
        np.testing.assert_array_equal(xdot[k], one)
        if jacobians:
            np.testing.assert_array_equal(Fx[k], fx)
            np.testing.assert_array_equal(Fu[k], fu)


def test_postures_alone_give_the_same_as_states():
    chain, x = _chain(3), _states(3)
    for f in (chain.mass_matrix_batch, chain.jacobian_batch, chain.fingertip_batch):
        np.testing.assert_array_equal(f(x[:, :3]), f(x))


def test_lists_fortran_order_and_views_are_accepted():
    chain, x = _chain(3), _states(3)
    want = chain.mass_matrix_batch(x)
    np.testing.assert_array_equal(chain.mass_matrix_batch(x.tolist()), want)
    np.testing.assert_array_equal(chain.mass_matrix_batch(np.asfortranarray(x)), want)
    wide = np.column_stack([x, x])  # wide[:, :6] is x as a non-contiguous view (row stride 12)
    np.testing.assert_array_equal(chain.mass_matrix_batch(wide[:, :6]), want)


def test_results_are_owned_c_ordered_arrays():
    chain, x = _chain(3), _states(3)
    M = chain.mass_matrix_batch(x)
    assert M.flags.c_contiguous and M.dtype == np.float64
    M[0, 0, 0] = 123.0  # writable, and no other result shares it
    assert chain.mass_matrix_batch(x)[0, 0, 0] != 123.0


def test_an_empty_batch_gives_empty_arrays():
    chain = _chain(3)
    x = np.zeros((0, 6))
    assert chain.mass_matrix_batch(x).shape == (0, 3, 3)
    assert chain.coriolis_batch(x).shape == (0, 3)
    xdot, Fx, Fu = fl.free_dynamics_batch(chain, x, np.zeros((0, 3)), jacobians=True)
    assert xdot.shape == (0, 6) and Fx.shape == (0, 6, 6) and Fu.shape == (0, 6, 3)


@pytest.mark.parametrize("bad", [np.zeros(6), np.zeros((4, 5)), np.zeros((4, 6, 1)), np.zeros((4, 7))])
def test_a_wrong_shape_names_the_argument_and_the_expected_shape(bad):
    chain = _chain(3)
    with pytest.raises(fl.InvalidArgument, match=r"Chain\.mass_matrix_batch: x must have shape \(K, 6\)") as e:
        chain.mass_matrix_batch(bad)
    assert e.value.field == "x" and "got (" in str(e.value)
    with pytest.raises(fl.InvalidArgument, match=r"Chain\.coriolis_batch: x must have shape \(K, 6\), got"):
        chain.coriolis_batch(np.zeros((4, 3)))  # postures carry no velocities


def test_free_dynamics_batch_checks_u_against_x():
    chain = _chain(3)
    with pytest.raises(fl.InvalidArgument, match=r"free_dynamics_batch: u must have shape \(4, 3\)") as e:
        fl.free_dynamics_batch(chain, np.zeros((4, 6)), np.zeros((5, 3)))
    assert e.value.field == "u"
    with pytest.raises(ValueError, match=r"u must have shape \(4, 3\).*got \(4, 2\)"):
        fl.free_dynamics_batch(chain, np.zeros((4, 6)), np.zeros((4, 2)))


def test_non_finite_and_non_numeric_input_are_named():
    chain, x = _chain(3), _states(3, 5)
    x[3, 1] = np.nan
    with pytest.raises(fl.InvalidArgument, match=r"x must be finite, got nan at index \(3, 1\)"):
        chain.fingertip_batch(x)
    with pytest.raises(fl.InvalidArgument, match=r"x must be a \(K, 6\)"):
        chain.fingertip_batch([["a"] * 6])


def test_a_non_finite_result_names_the_row():
    chain = _chain(3)
    x = np.zeros((3, 6))
    x[2, :3] = 1e308  # finite input whose angle sums overflow (as the per-state calls' finite_result)
    with pytest.raises(fl.NumericalError, match="at row 2 is not finite"):
        chain.fingertip_batch(x)


def _paper_closed_form(theta):
    """The paper's finger in numpy, independently of the engine: point masses m_i at the link ends, absolute angles
    phi_i = theta_1 + ... + theta_i; p_i = sum_{j <= i} l_j (cos phi_j, sin phi_j); J_i = dp_i/dtheta and
    M = sum_i m_i J_i^T J_i (eqs. 40-45)."""
    lengths, masses = np.array([0.06, 0.06, 0.05]), np.array([0.05, 0.05, 0.03])
    phi = np.cumsum(theta)
    M = np.zeros((3, 3))
    for i in range(3):
        J = np.zeros((2, 3))
        for j in range(i + 1):  # link j's end moves with every joint k <= j
            d = lengths[j] * np.array([-np.sin(phi[j]), np.cos(phi[j])])
            J[:, : j + 1] += d[:, None]
        M += masses[i] * J.T @ J
    tip = np.array([np.sum(lengths * np.cos(phi)), np.sum(lengths * np.sin(phi))])
    return M, J, tip


def test_the_fixed_size_engine_for_n3_agrees_with_the_closed_form():
    # n = 3 runs the fixed-size engine (issue 17, item 1); its M, J and fingertip against numpy's closed form.
    # Both are a few dozen flops on O(1) numbers (M ~ 1e-3 kg m^2, l ~ 0.06 m): agreement to 1e-15 absolute
    # (a few units of round-off of the largest entries, 2.2e-16 * 1e-2 * ~10 operations) says they are the same
    # model; a wrong mass, length or angle convention is off by > 1e-5.
    chain, x = _chain(3), _states(3)
    M, J, p = chain.mass_matrix_batch(x), chain.jacobian_batch(x), chain.fingertip_batch(x)
    for k in range(K):
        Mk, Jk, pk = _paper_closed_form(x[k, :3])
        np.testing.assert_allclose(M[k], Mk, rtol=0, atol=1e-15)
        np.testing.assert_allclose(J[k], Jk, rtol=0, atol=1e-15)
        np.testing.assert_allclose(p[k], pk, rtol=0, atol=1e-15)
