"""Theorem 2's predicted trajectory (ConstrainedLqDesign.rollout) and the cost of a trajectory
(ConstrainedLqDesign.trajectory_cost), against two independent references written here in NumPy: the closed-loop
simulation of the linearised DAE (eqs. 19-20, full coordinates, the multiplier solved from the constraint's
second difference at each step) under the design's own law, and a dense least-squares solve of the same
finite-horizon problem in full coordinates (no SVD realisation, no Riccati recursion)."""
import numpy as np
import pytest

import finger_lq as fl

DEG = np.pi / 180
THETA0 = np.array([60 * DEG, 30 * DEG, np.arccos(-0.6) - 90 * DEG])  # on the surface (docs/reference_problem.md)


def design(variant, horizon=40):
    s = fl.ConstrainedLqSettings.paper(3, 1, 1e-3, horizon)
    s.lambda_ref = np.array([0.1])
    if variant == "weighted":  # every term of the cost in play: Q, x_ref, x*, u about u0
        s.Q = 1e-3 * np.diag([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
        s.x_ref = np.concatenate([THETA0 + 0.01, np.zeros(3)])
        s.x_star = np.concatenate([THETA0 - 0.005, np.zeros(3)])
        s.u_ref_at_equilibrium = True
    return fl.design_constrained_lq(fl.Chain(), fl.Constraint.paper_surface(), THETA0, np.array([0.1]), s)


def start_on_manifold(d, seed=7):
    lin = d.linearisation
    E = np.vstack([lin.D, lin.D @ lin.A])
    y = 1e-2 * np.random.default_rng(seed).uniform(-1, 1, 6)
    return lin.x0 + y - E.T @ np.linalg.lstsq(E.T, y, rcond=None)[0]  # D dx = D A dx = 0, without V2


def constraint_maps(d):
    """The multiplier that keeps D dx_{k+1} = 0 (eq. 20): dl = Lx dx + Lu du, and the constrained step."""
    lin = d.linearisation
    DA = lin.D @ lin.A
    G = DA @ lin.C
    Lx, Lu = -np.linalg.solve(G, DA @ lin.A), -np.linalg.solve(G, DA @ lin.B)
    return Lx, Lu, lin.A + lin.C @ Lx, lin.B + lin.C @ Lu


def closed_loop(d, x_start):
    """The linearised DAE under the design's law u_k = d.control(x_k, k)."""
    lin = d.linearisation
    Lx, Lu, Ac, Bc = constraint_maps(d)
    xs, ls, us = [x_start], [], []
    for k in range(d.horizon):
        u = d.control(xs[-1], k)
        dx, du = xs[-1] - lin.x0, u - lin.u0
        us.append(u)
        ls.append(lin.lambda0 + Lx @ dx + Lu @ du)
        xs.append(lin.x0 + Ac @ dx + Bc @ du)
    return np.array(xs), np.array(ls), np.array(us)


def dense_optimum(d, x_start):
    """The same problem as one least-squares solve over du_0..N-1 (weights by their Cholesky factors)."""
    lin, s = d.linearisation, d.settings
    Lx, Lu, Ac, Bc = constraint_maps(d)
    x0, u0, l0 = lin.x0, lin.u0, lin.lambda0
    n, ns, N = len(u0), len(x0), d.horizon

    def root(W):  # W = F^T F for a PSD weight (zero allowed)
        w, V = np.linalg.eigh(0.5 * (W + W.T))
        return (V * np.sqrt(np.clip(w, 0, None))).T

    sQ, sP, sR, sQf = root(s.Q), root(s.P), root(s.R), root(s.Qf)
    x_ref = s.x_ref if len(s.x_ref) else np.zeros(ns)
    l_ref = s.lambda_ref if len(s.lambda_ref) else np.zeros(1)
    u_ref = u0 if s.u_ref_at_equilibrium else (s.u_ref if len(s.u_ref) else np.zeros(n))
    x_star = s.x_star if len(s.x_star) else x0
    rows, rhs = [], []
    Mx, ax = np.zeros((ns, N * n)), x_start - x0  # dx_k = Mx dU + ax
    for k in range(N):
        Mu = np.zeros((n, N * n))
        Mu[:, k * n:(k + 1) * n] = np.eye(n)
        rows += [sQ @ Mx, sP @ (Lx @ Mx + Lu @ Mu), sR @ Mu]
        rhs += [sQ @ (x0 + ax - x_ref), sP @ (l0 + Lx @ ax - l_ref), sR @ (u0 - u_ref)]
        Mx, ax = Ac @ Mx + Bc @ Mu, Ac @ ax
    rows.append(sQf @ Mx)
    rhs.append(sQf @ (x0 + ax - x_star))
    dU = np.linalg.lstsq(np.vstack(rows), -np.concatenate(rhs), rcond=None)[0].reshape(N, n)
    return open_loop(d, x_start, u0 + dU)


def open_loop(d, x_start, u):
    """States and multipliers of the linearised DAE under the controls u (N, n)."""
    lin = d.linearisation
    Lx, Lu, Ac, Bc = constraint_maps(d)
    xs, ls = [x_start], []
    for k in range(len(u)):
        dx, du = xs[-1] - lin.x0, u[k] - lin.u0
        ls.append(lin.lambda0 + Lx @ dx + Lu @ du)
        xs.append(lin.x0 + Ac @ dx + Bc @ du)
    return np.array(xs), np.array(ls), u


def direct_cost(d, x, lam, u):
    """The cost of eq. 18 (discretised, with the settings' references), summed term by term here."""
    s, lin = d.settings, d.linearisation
    x_ref = s.x_ref if len(s.x_ref) else np.zeros(len(lin.x0))
    u_ref = lin.u0 if s.u_ref_at_equilibrium else np.zeros(len(lin.u0))
    x_star = s.x_star if len(s.x_star) else lin.x0
    total = 0.0
    for k in range(len(u)):
        dx, dl, du = x[k] - x_ref, lam[k] - s.lambda_ref, u[k] - u_ref
        total += 0.5 * (dx @ s.Q @ dx + dl @ s.P @ dl + du @ s.R @ du)
    return total + 0.5 * (x[-1] - x_star) @ s.Qf @ (x[-1] - x_star)


@pytest.mark.parametrize("variant", ["paper", "weighted"])
def test_rollout_is_the_closed_loop_of_the_linear_model(variant):
    d = design(variant)
    x_start = start_on_manifold(d)
    r = d.rollout(x_start)
    N = d.horizon
    assert r.x.shape == (N + 1, 6) and r.u.shape == (N, 3) and r.lambda_.shape == (N, 1)
    assert r.xbar.shape == (N + 1, d.reduced_dim)
    xs, ls, us = closed_loop(d, x_start)
    # The same law on the same linear model, once in reduced coordinates (V2, W2: orthonormal / T^-1 to
    # eps cond(T equilibrated) ~6e3) and once in full ones: round-off amplified by cond(T) and N steps;
    # 1e-9 of each quantity's largest magnitude leaves 3-4 digits of margin over what we see (~1e-12).
    for got, ref in [(r.x - d.linearisation.x0, xs - d.linearisation.x0), (r.u, us), (r.lambda_, ls)]:
        assert np.max(np.abs(got - ref)) <= 1e-9 * np.max(np.abs(ref))


@pytest.mark.parametrize("variant", ["paper", "weighted"])
def test_rollout_is_the_dense_optimum_and_its_cost_is_the_value_function(variant):
    d = design(variant)
    x_start = start_on_manifold(d, seed=11)
    r = d.rollout(x_start)
    xs, ls, us = dense_optimum(d, x_start)
    # Controls: the paper's weights lose ~7 digits in the recursion (S_N ~ 1, S_0 ~ 1e-7; T ill-conditioned),
    # so 1e-5 of the largest control, as test_constrained_lq.py and the C++ dense-QP test use.
    assert np.max(np.abs(r.u - us)) <= 1e-5 * np.max(np.abs(us))
    # Costs: at the optimum the cost is flat (first order in the control error), so the costs agree to ~1e-10
    # relative even where the controls agree to 1e-5 of max; 1e-9 relative.
    dense_cost = d.trajectory_cost(xs, ls, us)
    assert abs(r.cost - dense_cost) <= 1e-9 * abs(dense_cost)
    # The rollout's cost, summed along it, is the value function V_0 = 1/2 xbar^T S_0 xbar + v_0^T xbar + c_0
    # of the backward sweep: two computations of one number; round-off of N sums, 1e-9 relative.
    assert abs(r.cost - d.predicted_cost(x_start)) <= 1e-9 * abs(r.cost)
    # design.trajectory_cost is the cost written out term by term (here in NumPy): the same sums, 1e-12 relative.
    assert abs(d.trajectory_cost(r.x, r.lambda_, r.u) - direct_cost(d, r.x, r.lambda_, r.u)) <= 1e-12 * abs(r.cost)
    # The optimum is a minimum: the model's trajectory under perturbed controls costs more.
    up = us.copy()
    up[3] += 1e-3
    assert d.trajectory_cost(*open_loop(d, x_start, up)) > dense_cost


def test_the_cost_names_the_argument_whose_shape_is_wrong():
    d = design("paper", horizon=5)
    r = d.rollout(d.linearisation.x0)
    with pytest.raises(fl.InvalidArgument, match=r"x must be \(6, 6\)") as e:
        d.trajectory_cost(r.x[:-1], r.lambda_, r.u)
    assert e.value.field == "x"
    with pytest.raises(fl.InvalidArgument, match="lambda") as e:
        d.trajectory_cost(r.x, r.lambda_[:-1], r.u)
    assert e.value.field == "lambda"
    with pytest.raises(fl.InvalidArgument) as e:
        d.rollout(np.zeros(5))
    assert e.value.field == "x_start"
    with pytest.raises(fl.InvalidArgument, match="finite"):
        d.rollout(np.full(6, np.nan))
