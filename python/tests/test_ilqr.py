"""Free-motion iLQR through the Python bindings: the paper's free phase, the policy, bad input."""
import math

import numpy as np
import pytest

import finger_lq as fl

DEG = math.pi / 180.0
X0 = np.array([78.41 * DEG, 28.04 * DEG, 28.09 * DEG, 0.0, 0.0, 0.0])
TARGET = np.array([60 * DEG, 30 * DEG, 36.8699 * DEG, 0.0, 0.0, 0.0])
DT, N, R = 1e-3, 500, 1e-4


def rollout_cost(chain, u):
    """J of docs/reference_problem.md by explicit Euler, written here independently of the solver."""
    x = X0.copy()
    J = 0.0
    for k in range(N):
        J += 0.5 * DT * R * float(u[k] @ u[k])
        xdot, _, _ = fl.free_dynamics(chain, x, u[k])
        x = x + DT * xdot
    return J + 0.5 * float((x - TARGET) @ (x - TARGET)), x


@pytest.fixture(scope="module")
def solved():
    chain = fl.Chain(fl.ChainParams.paper())
    cost = fl.QuadraticCost.terminal_and_effort(TARGET, R)
    solver = fl.Ilqr(chain, cost, DT, N)
    return chain, solver, solver.solve(X0)


def test_paper_free_phase_converges_to_target(solved):
    chain, _, res = solved
    assert res.status == fl.IlqrStatus.converged, res.brief_report()
    assert res.x.shape == (N + 1, 6) and res.u.shape == (N, 3)
    assert res.K.shape == (N, 3, 6) and res.k.shape == (N, 3)
    # Final posture within 1e-4 deg of theta0 (the bound), at rest.
    assert np.all(np.abs(res.x[-1, :3] - TARGET[:3]) / DEG <= 1e-4)
    assert np.all(np.abs(res.x[-1, 3:]) / DEG <= 1e-4)
    # The same cost by an independent rollout: round-off of 500 steps only.
    J, xN = rollout_cost(chain, res.u)
    assert J == pytest.approx(res.cost, rel=1e-10)
    assert np.allclose(xN, res.x[-1], rtol=0, atol=1e-12)
    # Robust mode never increases the cost.
    assert np.all(np.diff(res.cost_history) <= 0)
    assert len(res.trace) >= 1 and res.trace[0].cost_change > 0


def test_modes_reach_the_same_minimum(solved):
    chain, _, res = solved
    cost = fl.QuadraticCost.terminal_and_effort(TARGET, R)
    for mode in (fl.IlqrMode.paper, fl.IlqrMode.ddp):
        s = fl.IlqrSettings()
        s.mode = mode
        other = fl.Ilqr(chain, cost, DT, N, s).solve(X0)
        assert other.status == fl.IlqrStatus.converged, other.brief_report()
        # Stopping leaves <= 1e-15 J of expected reduction; 1e-10 relative tells minima apart.
        assert other.cost == pytest.approx(res.cost, rel=1e-10)


def test_warm_start_and_policy(solved):
    chain, solver, res = solved
    warm = solver.solve(X0, res.u)
    assert warm.status == fl.IlqrStatus.converged
    assert warm.iterations <= 2  # already stationary
    policy = fl.IlqrPolicy(res)
    # On the nominal the law gives the nominal control (round-off only).
    assert np.allclose(policy.feedback(res.x[100], 100), res.u[100], rtol=1e-12, atol=0)
    # u_k - K_k (x - x_k) by hand.
    dx = np.full(6, 1e-3)
    assert np.allclose(policy.feedback(res.x[7] + dx, 7), res.u[7] - res.K[7] @ dx, rtol=1e-12, atol=1e-15)
    assert policy.index_at(0.2505) == 250


def test_status_not_exception_and_settings_roundtrip(solved):
    chain, _, _ = solved
    s = fl.IlqrSettings()
    s.max_iterations = 2
    res = fl.Ilqr(chain, fl.QuadraticCost.terminal_and_effort(TARGET, R), DT, N, s).solve(X0)
    assert res.status == fl.IlqrStatus.iteration_limit
    assert res.iterations == 2 and len(res.cost_history) == 3


def test_bad_input_is_value_error_naming_the_field():
    chain = fl.Chain(fl.ChainParams.paper())
    cost = fl.QuadraticCost.terminal_and_effort(TARGET, R)
    with pytest.raises(ValueError, match="cost.R"):
        fl.QuadraticCost(np.zeros((6, 6)), -np.eye(3), np.eye(6), TARGET)
    with pytest.raises(ValueError, match="horizon"):
        fl.Ilqr(chain, cost, DT, 0)
    with pytest.raises(ValueError, match="dt"):
        fl.Ilqr(chain, cost, 0.0, N)
    solver = fl.Ilqr(chain, cost, DT, 10)
    with pytest.raises(ValueError, match="x0"):
        solver.solve(np.full(6, np.nan))
    with pytest.raises(ValueError, match="x0"):
        solver.solve(np.zeros(4))
    with pytest.raises(ValueError, match="u_init"):
        solver.solve(X0, np.zeros((9, 3)))
    s = fl.IlqrSettings()
    s.line_search_factor = 2.0
    with pytest.raises(ValueError, match="line_search_factor"):
        fl.Ilqr(chain, cost, DT, 10, s)


def test_a_three_link_chain_runs_the_fixed_size_engine_and_both_engines_agree(solved):
    """Ilqr picks the n = 3 engine for a 3-link chain (issue 17, item 1) and the run-time-sized one otherwise; the
    two are the same algorithm on the same discrete problem, so they take the same steps and end at the same
    optimum. They differ only in Eigen's kernels (fixed-size unrolled products against run-time loops), i.e. in
    round-off: the costs to 1e-12 relative and the controls to 1e-9 of their largest (the optimum is well
    conditioned in u: seen 5e-12). The gains are the last backward pass's, a Riccati recursion of 500 steps at
    iterates whose last steps are round-off (the relative gradient ends at its noise floor, 3e-5 to 6e-5 in
    either engine), so they agree less well: seen 1e-7 of their largest, checked at 1e-6."""
    chain, solver, res = solved
    assert solver.uses_fixed_size
    cost = fl.QuadraticCost.terminal_and_effort(TARGET, R)
    dynamic = fl.Ilqr(chain, cost, DT, N, engine="dynamic")
    assert not dynamic.uses_fixed_size
    other = dynamic.solve(X0)
    assert other.status == res.status and other.iterations == res.iterations
    assert other.cost == pytest.approx(res.cost, rel=1e-12)
    assert np.max(np.abs(other.u - res.u)) <= 1e-9 * np.max(np.abs(res.u))
    assert np.max(np.abs(other.K - res.K)) <= 1e-6 * np.max(np.abs(res.K))
    # Warm start, bounds and the cost of a trajectory go through the same engine.
    warm = solver.solve(X0, res.u)
    assert warm.iterations <= 1 and warm.cost == pytest.approx(res.cost, rel=1e-12)
    assert solver.total_cost(res.x, res.u) == pytest.approx(res.cost, rel=1e-12)
    four = fl.Chain(fl.ChainParams.uniform(4))
    assert not fl.Ilqr(four, fl.QuadraticCost.terminal_and_effort(np.zeros(8), R), DT, 10).uses_fixed_size


def test_the_fixed_size_engine_checks_sizes_before_it_copies():
    chain = fl.Chain(fl.ChainParams.paper())
    with pytest.raises(fl.InvalidArgument, match="cost's sizes") as e:
        fl.Ilqr(chain, fl.QuadraticCost.terminal_and_effort(np.zeros(8), R), DT, N)
    assert e.value.field == "cost"
    solver = fl.Ilqr(chain, fl.QuadraticCost.terminal_and_effort(TARGET, R), DT, 10)
    with pytest.raises(ValueError, match="lower"):
        solver.set_control_bounds(np.zeros(2), np.ones(3))
    with pytest.raises(ValueError, match="x0"):
        solver.solve(np.zeros(4))
    with pytest.raises(fl.InvalidArgument, match="engine") as e:
        fl.Ilqr(chain, fl.QuadraticCost.terminal_and_effort(TARGET, R), DT, N, engine="fast")
    assert e.value.field == "engine"
