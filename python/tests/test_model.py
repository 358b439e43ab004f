"""The model from Python: values against closed forms, Jacobians against the numerical twin,
and bad input as ValueError/TypeError naming the argument."""
import numpy as np
import pytest

import finger_lq as fl

DEG = np.pi / 180


def test_paper_contact_posture_is_on_the_surface():
    chain = fl.Chain(fl.ChainParams.paper())
    theta0 = np.array([60 * DEG, 30 * DEG, np.arccos(-0.6) - 90 * DEG])
    # cos(phi3) = -0.6 puts the tip exactly on x = 0 (docs/reference_problem.md); round-off ~1e-17 m.
    assert abs(chain.fingertip(theta0)[0]) < 1e-15
    # The printed 37 deg is 0.09 mm short of the surface (docs/reference_problem.md: Phi = -9.08e-5 m).
    assert fl.Constraint.paper_surface().value(chain.fingertip(np.array([60, 30, 37.0]) * DEG))[0] == pytest.approx(
        -9.08e-5, rel=1e-2
    )


def test_free_dynamics_jacobians_match_numerical_twin():
    chain = fl.Chain()
    rng = np.random.default_rng(3)
    x = rng.uniform(-1, 1, 6)
    u = rng.uniform(-0.05, 0.05, 3)
    xdot, Fx, Fu = fl.free_dynamics(chain, x, u, jacobians=True)
    Fx_fd, Fu_fd = fl.free_dynamics_numdiff(chain, x, u)
    # Central differences with h ~ 6e-6: ~1e-10 relative error; 1e-7 leaves margin (see test_utils.hpp).
    assert np.max(np.abs(Fx - Fx_fd)) <= 1e-7 * np.max(np.abs(Fx_fd))
    assert np.max(np.abs(Fu - Fu_fd)) <= 1e-7 * np.max(np.abs(Fu_fd))
    assert xdot.shape == (6,)


def test_contact_dynamics_returns_pressing_multiplier_at_equilibrium():
    chain = fl.Chain()
    surface = fl.Constraint.paper_surface()
    theta0 = np.array([60 * DEG, 30 * DEG, np.arccos(-0.6) - 90 * DEG])
    u0 = fl.constraint_jacobian(chain, surface, theta0).T @ np.array([0.1])
    xdot, lam = fl.contact_dynamics(chain, surface, np.r_[theta0, np.zeros(3)], u0)
    assert lam[0] == pytest.approx(0.1, rel=1e-12)  # round-off of a 3x3 solve
    assert np.max(np.abs(xdot)) < 1e-12


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("lengths", np.array([0.06, 0.0, 0.05]), "lengths[1] must be > 0"),
        ("masses", np.array([0.05, -1.0, 0.03]), "masses[1] must be > 0"),
        ("masses", np.array([0.05, np.nan, 0.03]), "masses must be finite"),
        ("masses", np.array([0.05, 0.05]), "masses must have size 3, got 2"),
    ],
)
def test_bad_parameters_raise_value_error_naming_the_field(field, value, message):
    p = fl.ChainParams.paper()
    setattr(p, field, value)
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        fl.Chain(p)


def test_bad_vectors_raise_clear_errors():
    chain = fl.Chain()
    with pytest.raises(ValueError, match="theta must have size 3, got 4"):
        chain.mass_matrix(np.zeros(4))
    with pytest.raises(ValueError, match="theta must be finite"):
        chain.mass_matrix(np.array([0.0, np.inf, 0.0]))
    with pytest.raises(ValueError, match="x must have size 6, got 5"):
        fl.free_dynamics(chain, np.zeros(5), np.zeros(3))
    with pytest.raises(TypeError):
        chain.mass_matrix(np.zeros((1, 3)))
    with pytest.raises(TypeError):
        chain.mass_matrix(None)
    with pytest.raises(ValueError, match="normal must be non-zero"):
        fl.Constraint.line(np.zeros(2), 0.0)


def test_singular_posture_raises_runtime_error_naming_rank():
    chain = fl.Chain()
    pin_tip = fl.Constraint.pinned(np.array([0.17, 0.0]))
    with pytest.raises(RuntimeError, match="got rank 1"):
        fl.contact_dynamics(chain, pin_tip, np.zeros(6), np.zeros(3))
