"""The constrained LQ regulator (Theorem 2) from Python: every intermediate matrix readable, the
realisation's identities, the controls against an independent dense least-squares solve written here
in NumPy (full coordinates, no SVD realisation), and bad input as ValueError / RuntimeError."""
import numpy as np
import pytest

import finger_lq as fl

DEG = np.pi / 180
THETA0 = np.array([60 * DEG, 30 * DEG, np.arccos(-0.6) - 90 * DEG])  # on the surface (docs/reference_problem.md)
EPS = np.finfo(float).eps


def paper_design(lambda_ref=None, horizon=30):
    s = fl.ConstrainedLqSettings.paper(3, 1, 1e-3, horizon)
    if lambda_ref is not None:
        s.lambda_ref = np.array([lambda_ref])
    return fl.design_constrained_lq(fl.Chain(), fl.Constraint.paper_surface(), THETA0, np.array([0.1]), s)


def test_paper_relative_degrees_and_reduced_size():
    d = paper_design()
    re = d.realisation
    assert re.degrees.sigma == [2] and re.degrees.r == [2]
    assert re.reduced_dim == 4 and re.V2.shape == (6, 4) and re.W2.shape == (6, 4)
    for name in ["Gamma", "U", "V1", "V2", "T", "Tinv", "W1", "W2", "G", "H", "L", "Abar", "Bbar", "Dbar", "Ebar"]:
        assert np.all(np.isfinite(getattr(re, name))), name
    assert len(d.riccati.S) == d.horizon + 1 and len(d.riccati.K) == d.horizon


def test_realisation_identities():
    d = paper_design()
    lin, re = d.linearisation, d.realisation
    # Round-off of products of computed factors; T^-1 is accurate to eps cond(T equilibrated) (~6e3 here).
    assert np.linalg.norm(re.V2.T @ lin.C) <= 100 * EPS * np.linalg.norm(lin.C)
    assert np.linalg.norm(re.Gamma @ re.V2) <= 100 * EPS * np.linalg.norm(re.Gamma)
    kT = re.T_equilibrated_condition
    assert np.linalg.norm(lin.D @ re.W2) <= 100 * EPS * kT * np.linalg.norm(lin.D) * np.linalg.norm(re.W2)
    assert np.linalg.norm(re.V2.T @ re.W2 - np.eye(4)) <= 100 * EPS * kT
    assert np.linalg.norm(re.T @ re.Tinv - np.eye(6)) <= 100 * EPS * re.T_condition


def dense_controls(d, x_init):
    """The same finite-horizon problem as one least-squares solve in full coordinates (NumPy, no SVD)."""
    lin, s = d.linearisation, d.settings
    A, B, C, D = lin.A, lin.B, lin.C, lin.D
    x0, u0, l0 = lin.x0, lin.u0, lin.lambda0
    n, ns, N = len(u0), len(x0), d.horizon
    DA = D @ A
    G = DA @ C
    Lx, Lu = -np.linalg.solve(G, DA @ A), -np.linalg.solve(G, DA @ B)  # multiplier from D A dx_{k+1} = 0
    Ac, Bc = A + C @ Lx, B + C @ Lu
    lref = s.lambda_ref if len(s.lambda_ref) else np.zeros(1)
    sP, sR = np.sqrt(s.P[0, 0]), np.sqrt(s.R[0, 0])  # P, R are multiples of I for the paper
    rows, rhs = [], []
    Mx, ax = np.zeros((ns, N * n)), x_init - x0
    for k in range(N):
        Mu = np.zeros((n, N * n))
        Mu[:, k * n:(k + 1) * n] = np.eye(n)
        rows.append(sP * (Lx @ Mx + Lu @ Mu))
        rhs.append(sP * (l0 + Lx @ ax - lref))
        rows.append(sR * Mu)
        rhs.append(sR * u0)
        Mx, ax = Ac @ Mx + Bc @ Mu, Ac @ ax
    rows.append(Mx)  # Qf = I, Q = 0, x* = x0
    rhs.append(x0 + ax - x0)
    dU = np.linalg.lstsq(np.vstack(rows), -np.concatenate(rhs), rcond=None)[0]
    # Roll out to get the closed-loop states (the law depends on x_k).
    xs, us = [x_init], []
    for k in range(N):
        u = u0 + dU[k * n:(k + 1) * n]
        us.append(u)
        dx = xs[-1] - x0
        xs.append(x0 + Ac @ dx + Bc @ (u - u0))
    return np.array(us)


@pytest.mark.parametrize("lambda_ref", [None, 0.1])
def test_theorem2_equals_dense_least_squares(lambda_ref):
    d = paper_design(lambda_ref)
    lin = d.linearisation
    rng = np.random.default_rng(7)
    E = np.vstack([lin.D, lin.D @ lin.A])
    y = 1e-2 * rng.uniform(-1, 1, 6)
    x_init = lin.x0 + y - E.T @ np.linalg.lstsq(E.T, y, rcond=None)[0]  # on the manifold, without V2
    dense = dense_controls(d, x_init)
    ctl = fl.ConstrainedLqController(d)
    DA = lin.D @ lin.A
    x, us = x_init.copy(), []
    for k in range(d.horizon):
        u = ctl.compute(x, k)
        assert np.allclose(u, d.control(x, k), rtol=0, atol=1e-12 * np.max(np.abs(u)))
        us.append(u)
        dx, du = x - lin.x0, u - lin.u0
        free = lin.A @ dx + lin.B @ du
        dl = -np.linalg.solve(DA @ lin.C, DA @ free)
        x = lin.x0 + free + lin.C @ dl
    us = np.array(us)
    # The paper's weights lose ~7 digits in the recursion (S_N ~ 1, S_0 ~ 1e-7; T ill-conditioned): 1e-5
    # of the largest control, as in the C++ test.
    assert np.max(np.abs(us - dense)) <= 1e-5 * np.max(np.abs(dense))


def test_controller_after_horizon_and_off_surface():
    d = paper_design(0.1)
    ctl = fl.ConstrainedLqController(d)
    x = ctl.x0.copy()
    x[0] -= 0.02  # free flight: projected with V2^T
    assert np.all(np.isfinite(ctl.compute(x, 0)))
    if ctl.uses_steady_state:
        assert np.allclose(ctl.gain(10 ** 6), d.steady_state.Kx @ d.realisation.V2.T, rtol=0, atol=1e-12)
    assert ctl.gain(0).shape == (3, 6)


def test_projection_of_printed_equilibrium():
    s = fl.LinearisationSettings()
    s.projection = fl.EquilibriumProjection.GAUSS_NEWTON
    lin = fl.linearise_dae(fl.Chain(), fl.Constraint.paper_surface(), np.array([60, 30, 37.0]) * DEG, np.array([0.1]), s)
    assert lin.projected and abs(lin.phi[0]) <= s.projection_tolerance
    assert lin.phi_given[0] == pytest.approx(-9.08e-5, rel=1e-2)


def test_bad_input():
    chain, surf = fl.Chain(), fl.Constraint.paper_surface()
    s = fl.ConstrainedLqSettings.paper()
    s.R = np.zeros((3, 3))
    with pytest.raises(ValueError, match="R must be positive definite"):
        fl.design_constrained_lq(chain, surf, THETA0, np.array([0.1]), s)
    s = fl.ConstrainedLqSettings.paper()
    s.P = -np.eye(1)
    with pytest.raises(ValueError, match="P must be positive semi-definite"):
        fl.design_constrained_lq(chain, surf, THETA0, np.array([0.1]), s)
    s = fl.ConstrainedLqSettings.paper()
    with pytest.raises(ValueError, match="theta0"):
        fl.design_constrained_lq(chain, surf, np.zeros(4), np.array([0.1]), s)
    with pytest.raises(RuntimeError, match="got rank 0"):
        fl.design_constrained_lq(chain, fl.Constraint.line(np.array([1.0, 0.0]), 0.17), np.zeros(3), np.array([0.1]), s)
    ctl = fl.ConstrainedLqController(paper_design())
    with pytest.raises(ValueError, match="x must have size 6"):
        ctl.compute(np.zeros(5), 0)
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="sigma_0 = 2 > r_0 = 1"):
        fl.relative_degrees(A, np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]))
