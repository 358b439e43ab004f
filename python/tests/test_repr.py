"""Every class of the engine prints as Name(field=value, ...) with its important fields, short, never as
<... object at 0x...>."""
import enum

import numpy as np
import pytest

import finger_lq as fl
from finger_lq import _core

THETA0 = np.array([np.radians(60.0), np.radians(30.0), np.arccos(-0.6) - np.pi / 2])
X0 = np.r_[np.radians([78.41, 28.04, 28.09]), np.zeros(3)]


def _classes():
    """The engine's bound classes (its enums print as nanobind makes them, Name.member)."""
    return [c for c in vars(_core).values()
            if isinstance(c, type) and not issubclass(c, enum.Enum) and not issubclass(c, BaseException)]


def test_every_bound_class_defines_its_repr():
    missing = [c.__name__ for c in _classes() if "__repr__" not in vars(c)]
    assert missing == []


@pytest.fixture(scope="module")
def objects():
    chain, surface = fl.Chain(), fl.Constraint.paper_surface()
    design = fl.design_constrained_lq(chain, surface, THETA0, np.array([0.1]), fl.ConstrainedLqSettings.paper())
    cost = fl.QuadraticCost.terminal_and_effort(X0, 1e-4)
    solver = fl.Ilqr(chain, cost, 1e-3, 20)
    ilqr = solver.solve(X0)
    sim_settings = fl.SimSettings()
    sim_settings.t_final = 0.01
    sim = fl.simulate(chain, surface, X0, lambda x, t, k: np.zeros(3), sim_settings)
    task = fl.TaskConfig.paper()
    return [
        fl.ChainParams.paper(), fl.ChainParams.uniform(4), chain, surface, fl.Constraint.pinned(np.array([0.1, 0.0])),
        sim_settings, sim, sim.events, fl.IlqrSettings(), cost, ilqr, ilqr.trace[0], solver, fl.IlqrPolicy(ilqr),
        fl.LinearisationSettings(), fl.RealisationSettings(), fl.ConstrainedLqSettings.paper(), design,
        design.linearisation, design.realisation, design.realisation.degrees, design.cost, design.riccati,
        design.steady_state, fl.ConstrainedLqController(design),
        fl.SwitchedPolicy(fl.IlqrPolicy(ilqr), fl.ConstrainedLqController(design), 5), task, fl.run_task(task),
    ]


def test_each_repr_is_short_and_named(objects):
    for obj in objects:
        for o in (obj if isinstance(obj, list) else [obj]):
            text = repr(o)
            assert text.startswith(type(o).__name__ + "(") and text.endswith(")"), text
            assert " object at 0x" not in text and "\n" not in text
            assert len(text) <= 240, text  # one line of a terminal or two: "short"


def test_the_important_fields_are_shown(objects):
    assert repr(fl.ChainParams.paper()) == "ChainParams(lengths=[0.06, 0.06, 0.05], masses=[0.05, 0.05, 0.03])"
    p = fl.ChainParams.paper()
    p.inertias = np.array([1e-5, 1e-5, 1e-5])
    assert "inertias=[1e-05, 1e-05, 1e-05]" in repr(p) and "com_offsets=" in repr(p)
    assert repr(fl.Chain()).startswith("Chain(ChainParams(lengths=")
    assert repr(fl.Constraint.paper_surface()) == "Constraint(m=1, normal=[1, 0], offset=[0])"
    assert repr(fl.IlqrSettings()).startswith("IlqrSettings(mode=robust, max_iterations=")
    task = repr(fl.TaskConfig.paper())
    assert "n=3" in task and "dt=0.001" in task and "lambda_ref=0.1" in task
    assert "lambda_ref=None" in repr(fl.TaskConfig.paper_as_printed())
    result = objects[-1]
    assert repr(result).startswith(f"TaskResult(ok={result.ok}, rows={result.series.shape[0]}")
    ilqr = objects[10]
    assert f"iterations={ilqr.iterations}" in repr(ilqr) and "horizon=20" in repr(ilqr)
