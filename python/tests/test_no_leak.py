"""No reference leak: a process that imports finger_lq, does representative work with every front end and
exits shows none of nanobind's "leaked ..." reports (which nanobind prints at exit for every bound instance,
type or function still alive).

pytest itself used to end with "leaked 4 instances ... ChainParams": those were test_model_pinocchio's
parametrize values, which hypothesis' module cache kept alive past nanobind's check (see that file)."""
import subprocess
import sys
import textwrap

WORK = textwrap.dedent("""
    import pickle
    import numpy as np
    import finger_lq as fl

    chain = fl.Chain(fl.ChainParams.paper())
    x = np.c_[np.full((5, 3), 0.3), np.zeros((5, 3))]
    chain.mass_matrix_batch(x)
    fl.free_dynamics_batch(chain, x, np.zeros((5, 3)), jacobians=True)
    task = fl.TaskConfig.paper()
    task.chain.masses = task.chain.masses * 1.1  # a ChainParams viewed through its TaskConfig
    params = task.chain
    result = fl.run_task(task)
    repr(result), repr(result.config), repr(params), result.summary
    pickle.loads(pickle.dumps(task))
    policy_x0 = np.r_[np.radians([78.41, 28.04, 28.09]), np.zeros(3)]
    ilqr = fl.Ilqr(chain, fl.QuadraticCost.terminal_and_effort(policy_x0, 1e-4), 1e-3, 20).solve(policy_x0)
    fl.IlqrPolicy(ilqr)
    settings = fl.SimSettings()
    settings.t_final = 0.01
    fl.simulate(chain, fl.Constraint.paper_surface(), policy_x0, lambda x, t, k: np.zeros(3), settings)
    for bad in (lambda: fl.free_dynamics(chain, np.zeros(5), np.zeros(3)),
                lambda: fl.contact_dynamics(chain, fl.Constraint.pinned(np.array([0.17, 0.0])), np.zeros(6),
                                            np.zeros(3))):
        try:
            bad()
        except fl.Error as e:
            kept = e  # an exception kept to the end, with its traceback
""")


def _leak_lines(script):
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return [line for line in done.stderr.splitlines() if "leaked" in line]


def test_a_process_doing_representative_work_leaks_nothing():
    leaks = _leak_lines(WORK)
    assert leaks == [], "\n".join(leaks)


def test_the_check_sees_a_leak_when_there_is_one():
    """The check above can fail: one reference too many on a ChainParams is reported at exit."""
    leaks = _leak_lines("import ctypes, finger_lq as fl\n"
                        "p = fl.ChainParams.paper()\n"
                        "ctypes.pythonapi.Py_IncRef(ctypes.py_object(p))\n")
    assert any("leaked 1 instances" in line for line in leaks), leaks
