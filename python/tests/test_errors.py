"""The exception hierarchy: the engine's InvalidArgument and NumericalError (errors.hpp) arrive as
finger_lq.InvalidArgument (a ValueError) with the field, and finger_lq.NumericalError (a RuntimeError) with
what failed and the ranks, from every front end: the model calls, the settings, the task and its files."""
import pickle
import re
from pathlib import Path

import numpy as np
import pytest

import finger_lq as fl

THETA0 = np.array([np.radians(60.0), np.radians(30.0), np.arccos(-0.6) - np.pi / 2])


def test_the_hierarchy():
    assert issubclass(fl.InvalidArgument, ValueError) and issubclass(fl.InvalidArgument, fl.Error)
    assert issubclass(fl.NumericalError, RuntimeError) and issubclass(fl.NumericalError, fl.Error)
    assert not issubclass(fl.InvalidArgument, RuntimeError) and not issubclass(fl.NumericalError, ValueError)
    assert fl.errors.InvalidArgument is fl.InvalidArgument


@pytest.mark.parametrize("call, field", [
    (lambda: fl.free_dynamics(fl.Chain(), np.zeros(5), np.zeros(3)), "x"),
    (lambda: fl.Chain().mass_matrix(np.array([0.0, np.nan, 0.0])), "theta"),
    (lambda: fl.ChainParams.point_masses(np.array([0.06, -1.0]), np.array([0.1, 0.1])).validate(), "lengths"),
    (lambda: fl.QuadraticCost(np.eye(6), -np.eye(3), np.eye(6), np.zeros(6)), "cost.R"),
])
def test_an_invalid_argument_names_its_field(call, field):
    with pytest.raises(fl.InvalidArgument) as e:
        call()
    assert e.value.field == field and field in str(e.value)


def test_settings_name_the_field():
    s = fl.IlqrSettings()
    s.armijo = 2.0
    with pytest.raises(fl.InvalidArgument, match="armijo") as e:
        s.validate()
    assert e.value.field == "armijo"
    sim = fl.SimSettings()
    sim.dt = -1.0
    with pytest.raises(fl.InvalidArgument) as e:
        sim.validate()
    assert e.value.field == "dt"  # the message says "dt [s]"; the field is the attribute's name
    c = fl.ConstrainedLqSettings.paper()
    c.P = -np.eye(1)
    with pytest.raises(fl.InvalidArgument) as e:
        c.validate(3, 1)
    assert e.value.field == "P"


def test_a_task_names_the_key():
    c = fl.TaskConfig.paper()
    c.dt = -1.0
    with pytest.raises(fl.InvalidArgument) as e:
        c.validate()
    assert e.value.field == "timing.dt"
    c = fl.TaskConfig.paper()
    c.chain.masses = np.array([0.05, -0.05, 0.03])
    with pytest.raises(fl.InvalidArgument) as e:
        c.validate()
    assert e.value.field == "model.masses" and str(e.value).startswith("task: model.masses")
    with pytest.raises(fl.InvalidArgument) as e:
        fl.run_task(c)
    assert e.value.field == "model.masses"


def test_a_task_file_names_the_key():
    with pytest.raises(fl.InvalidArgument) as e:
        fl.load_task_yaml("timing:\n  dt: fast\n")
    assert e.value.field == "timing.dt" and str(e.value).startswith("config <string>")


def test_an_error_without_a_field_has_none():
    with pytest.raises(fl.InvalidArgument) as e:
        fl.Constraint.line(np.zeros(2), 0.0)
    assert e.value.field is None


def test_a_rank_loss_carries_the_ranks():
    pin_tip = fl.Constraint.pinned(np.array([0.17, 0.0]))  # the stretched finger's tip cannot move along itself
    with pytest.raises(fl.NumericalError, match="got rank 1") as e:
        fl.contact_dynamics(fl.Chain(), pin_tip, np.zeros(6), np.zeros(3))
    assert (e.value.quantity, e.value.rank, e.value.expected_rank) == ("J_Phi", 1, 2)
    reach = fl.Constraint.line(np.array([1.0, 0.0]), 0.17)
    with pytest.raises(fl.NumericalError, match="got rank 0") as e:
        fl.design_constrained_lq(fl.Chain(), reach, np.zeros(3), np.array([0.1]), fl.ConstrainedLqSettings.paper())
    assert (e.value.quantity, e.value.rank, e.value.expected_rank) == ("J_Phi", 0, 1)


def test_a_numerical_error_without_ranks_has_none():
    with pytest.raises(fl.NumericalError) as e:
        fl.apply_impact(fl.Chain(), fl.Constraint.pinned(np.array([0.17, 0.0])), np.zeros(3), np.zeros(3))
    assert e.value.rank is None and e.value.expected_rank is None


def test_the_errors_pickle_with_their_attributes():
    """Process pools and Dask workers send exceptions back pickled."""
    with pytest.raises(fl.InvalidArgument) as e:
        fl.free_dynamics(fl.Chain(), np.zeros(5), np.zeros(3))
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is fl.InvalidArgument and back.field == "x" and str(back) == str(e.value)
    with pytest.raises(fl.NumericalError) as e:
        fl.contact_dynamics(fl.Chain(), fl.Constraint.pinned(np.array([0.17, 0.0])), np.zeros(6), np.zeros(3))
    back = pickle.loads(pickle.dumps(e.value))
    assert (back.quantity, back.rank, back.expected_rank) == ("J_Phi", 1, 2)


def test_one_except_catches_both():
    for call in (lambda: fl.free_dynamics(fl.Chain(), np.zeros(5), np.zeros(3)),
                 lambda: fl.contact_dynamics(fl.Chain(), fl.Constraint.pinned(np.array([0.17, 0.0])),
                                             np.zeros(6), np.zeros(3))):
        with pytest.raises(fl.Error):
            call()


def test_the_readme_example_runs(capsys):
    text = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    start = text.index("<!-- example: errors")
    block = re.compile(r"```python\n(.*?)```", re.S).search(text, start).group(1)
    exec(compile(block, "README.md", "exec"), {})
    assert capsys.readouterr().out == "J_Phi 1 2\n"
