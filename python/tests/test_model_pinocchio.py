"""The chain's M and nonlinear effects against Pinocchio, an independent rigid-body library.

Pinocchio computes M by the composite rigid body algorithm and C + G by recursive Newton-Euler
on a 3-D model with revolute-z joints; finger_lq uses a closed form in absolute angles. Both are
exact up to round-off, so they must agree to 1e-12 relative (a few hundred ulps of the O(1e-3)
entries: far below any modelling error, which would be O(1) relative).
"""
import numpy as np
import pytest

import finger_lq as fl

pin = pytest.importorskip("pinocchio")

REL = 1e-12  # round-off only: see the module docstring


def pinocchio_chain(params):
    model = pin.Model()
    parent = 0
    for i in range(params.dof):
        offset = 0.0 if i == 0 else params.lengths[i - 1]
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i}")
        inertia = pin.Inertia(
            params.masses[i],
            np.array([params.com_offsets[i], 0.0, 0.0]),
            np.diag([0.0, 0.0, params.inertias[i]]),
        )
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        parent = joint
    model.gravity.linear = np.array([params.gravity[0], params.gravity[1], 0.0])
    return model


def rich_params(n):
    p = fl.ChainParams.uniform(n)
    lengths = p.lengths
    masses = p.masses * (1.0 + 0.3 * np.arange(n))
    p.masses = masses
    p.com_offsets = lengths * 0.55
    p.inertias = masses * lengths**2 / 12.0
    p.gravity = np.array([0.4, -9.81])
    return p


# Makers, not ChainParams: once a hypothesis test has run, hypothesis' lru_cache of module constants
# (constants_from_module) holds this module, hence this function's parametrize mark and what is in it, past
# nanobind's check at exit, which reported four ChainParams instances as leaked.
@pytest.mark.parametrize(
    "make_params",
    [fl.ChainParams.paper, lambda: fl.ChainParams.uniform(6), lambda: rich_params(3), lambda: rich_params(6)],
    ids=["paper-n3", "uniform-n6", "rich-n3", "rich-n6"],
)
def test_mass_matrix_and_nonlinear_effects_match_pinocchio(make_params):
    params = make_params()
    chain = fl.Chain(params)
    model = pinocchio_chain(params)
    data = model.createData()
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, params.dof)
        v = rng.uniform(-5, 5, params.dof)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        M = chain.mass_matrix(q)
        assert np.max(np.abs(M - M_pin)) <= REL * np.max(np.abs(M_pin))
        nle_pin = pin.nonLinearEffects(model, data, q, v)
        nle = chain.nonlinear_effects(q, v)
        assert np.max(np.abs(nle - nle_pin)) <= REL * np.max(np.abs(nle_pin))


def test_fingertip_matches_pinocchio_forward_kinematics():
    params = fl.ChainParams.paper()
    model = pinocchio_chain(params)
    frame = model.addFrame(
        pin.Frame("tip", params.dof, 0, pin.SE3(np.eye(3), np.array([params.lengths[-1], 0, 0])), pin.FrameType.OP_FRAME)
    )
    data = model.createData()
    q = np.deg2rad([60.0, 30.0, 36.8699])
    pin.framesForwardKinematics(model, data, q)
    tip = data.oMf[frame].translation[:2]
    # Forward kinematics: a handful of trig evaluations; round-off ~1e-17 m on 0.15 m.
    assert np.allclose(fl.Chain(params).fingertip(q), tip, rtol=0, atol=1e-15)
