"""A run works on its own copy of the TaskConfig: changing the caller's config while run_task runs
(from the progress callback, or from another thread while the GIL is released) neither crashes the
interpreter nor changes the result. (It validated the config, then read it live: a segfault.)"""
import threading

import numpy as np

import finger_lq as fl


def _mutate(c):
    # Every kind of field a run reads: sizes (a 5-link finger), timing and solver settings.
    c.chain = fl.ChainParams.uniform(5)
    c.theta_start_deg = np.full(5, 10.0)
    c.theta0_deg = np.full(5, 20.0)
    c.dt = 0.5
    c.t_final = 1e-3
    c.free_max_iterations = 1


def test_changing_the_config_from_the_progress_callback_changes_nothing():
    reference = fl.run_task(fl.TaskConfig.paper()).series_csv()
    c = fl.TaskConfig.paper()
    r = fl.run_task(c, progress=lambda stage, f: _mutate(c))
    assert c.chain.dof == 5  # the caller's object did change
    assert r.series_csv() == reference  # the run did not see it: same bytes as an undisturbed run
    assert r.config.chain.dof == 3


def test_changing_the_config_from_another_thread_changes_nothing():
    reference = fl.run_task(fl.TaskConfig.paper()).series_csv()
    c = fl.TaskConfig.paper()
    started, done = threading.Event(), threading.Event()

    def hammer():
        # From the run's first progress report to its end, while the run has released the GIL.
        started.wait()
        flip = False
        while not done.is_set():
            _mutate(c) if flip else setattr(c, "chain", fl.ChainParams.uniform(7))
            flip = not flip

    t = threading.Thread(target=hammer)
    t.start()
    try:
        r = fl.run_task(c, progress=lambda stage, f: started.set())
    finally:
        started.set()
        done.set()
        t.join()
    assert r.series_csv() == reference
