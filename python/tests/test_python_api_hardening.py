"""The Python API used carelessly: the types it takes, the paths it takes, pickling, Ctrl-C."""
import os
import pickle
import signal
import threading
import time
from pathlib import Path

import pytest

import finger_lq as fl

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "apps" / "paper.yaml"


def test_enum_fields_take_only_their_enum():
    c = fl.TaskConfig.paper()
    for field, value in (("free_mode", fl.IlqrMode.ddp), ("contact_model", fl.ContactModel.Unilateral),
                         ("contact_horizon", fl.ContactHorizon.paper_window),
                         ("contact_torque_reference", fl.TorqueReference.equilibrium),
                         ("weight_scaling", fl.WeightScaling.absolute),
                         ("contact_discretisation", fl.Discretisation.zoh),
                         ("stability_check", fl.StabilityCheck.error)):
        setattr(c, field, value)
        assert getattr(c, field) == value
        for wrong in (True, 1, "ddp"):
            with pytest.raises(TypeError, match=field):
                setattr(c, field, wrong)
        assert getattr(c, field) == value  # unchanged


def test_paths_are_str_or_pathlike_and_a_nul_is_refused(tmp_path):
    assert fl.load_task(PAPER).t_switch == fl.load_task(str(PAPER)).t_switch  # pathlib.Path
    with pytest.raises(ValueError, match="NUL"):
        fl.load_task(str(PAPER) + "\0ignored")
    with pytest.raises(TypeError):
        fl.load_task(bytes(PAPER))
    r = fl.run_task(fl.TaskConfig.paper())
    written = r.write(tmp_path / "out")  # pathlib.Path
    assert len(written) == 5 and (tmp_path / "out" / "series.csv").exists()


def test_an_invalid_config_fails_when_pickled_not_in_the_worker():
    c = fl.TaskConfig.paper()
    c.t_switch = 0.7  # after t_contact
    with pytest.raises(ValueError, match="cannot pickle an invalid TaskConfig: .*timing.t_switch"):
        pickle.dumps(c)
    good = fl.TaskConfig.paper()
    assert pickle.loads(pickle.dumps(good)).to_yaml() == good.to_yaml()


@pytest.fixture
def python_sigint_handler():
    """Python's own Ctrl-C handler for the test. A process started with SIGINT ignored (a shell's background job,
    some CI runners) keeps SIG_IGN, and Python then raises no KeyboardInterrupt at all: these tests are about what
    the engine does with one, not about the parent's disposition."""
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_the_run_at_the_next_stage(python_sigint_handler):
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    stages, timers = [], []

    def progress(stage, f):
        stages.append(stage)
        if stage == "free-phase iLQR" and not timers:  # from another thread, while the GIL is released
            timers.append(threading.Timer(0.001, os.kill, (os.getpid(), signal.SIGINT)))
            timers[-1].start()

    interrupted = False
    try:
        fl.run_task(fl.TaskConfig.paper(), progress=progress)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        try:  # a signal that landed after the run ended is taken here, not by pytest
            for t in timers:
                t.join()
            time.sleep(0.05)
        except KeyboardInterrupt:
            pass
    assert interrupted
    assert "done" not in stages  # the run stopped before its end


def test_ctrl_c_stops_a_long_stage_inside_it(python_sigint_handler):
    # The iLQR reports each iteration, so Ctrl-C stops it there rather than after the stage (a long
    # solve, e.g. max_iterations 1e5, would otherwise run to its end first).
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    stages = []

    def progress(stage, f):
        stages.append(stage)
        if stages.count("free-phase iLQR") == 2:  # the solve's second iteration
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        fl.run_task(fl.TaskConfig.paper(), progress=progress)
    assert stages.count("free-phase iLQR") == 2
    assert "simulation" not in stages


def test_the_plotter_clears_a_killed_plotters_temporaries(tmp_path):
    from finger_lq import plot

    dead = tmp_path / ".fig2_joint_angles.999999999.tmp.png"  # no such pid
    alive = tmp_path / f".fig3_joint_torques.{os.getppid()}.tmp.png"  # a plotter still running
    mine = tmp_path / "notes.tmp.png"  # not a plotter's name
    for p in (dead, alive, mine):
        p.write_bytes(b"partial")
    plot.remove_stale_temporaries(tmp_path)
    assert not dead.exists() and alive.exists() and mine.exists()


def test_a_hand_edited_summary_is_one_line_not_a_traceback(tmp_path):
    pytest.importorskip("matplotlib")
    import json
    import subprocess
    import sys

    out = tmp_path / "run"
    fl.run_task(fl.TaskConfig.paper()).write(out)
    summary = json.loads((out / "summary.json").read_text())
    del summary["simulation"]
    (out / "summary.json").write_text(json.dumps(summary))
    r = subprocess.run([sys.executable, "-m", "finger_lq", "plot", str(out)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 1
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "not a finger_lq output as written" in r.stderr
