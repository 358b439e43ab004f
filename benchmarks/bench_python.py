#!/usr/bin/env python3
"""The paper's task from Python: runs per second on one thread and on every core (run_task releases the
GIL, so threads scale), and the overhead of the Python call: the wall time of run_task against the C++
time of the same run (timings stages_s.total, measured inside the engine), and the per-call cost of small
calls (Chain.mass_matrix, free_dynamics) whose C++ cost BENCHMARKS.md's Model table gives; and Ilqr.solve on
the paper's free phase (explicit Euler, r = 1e-4, N = 500, from zero torque: bench_ilqr's problem) with the
engine Python picks for n = 3 (fixed-size) and with the run-time-sized one, against the fixed-size C++
benchmark in the same run when its path is given; simulate() of bench_sim's tapping scenario likewise,
against bench_sim; and the tapping run under the task's laws (the free-phase iLQR plan, then the contact
regulator of eq. 24) as native policies (a SwitchedPolicy of IlqrPolicy and ConstrainedLqController, run in
C++ with no Python call per step), against bench_sim's row of the same laws in C++ and against the
simulation stage of run_task for the same laws (the library's own build, timed inside the engine).
Figures only.

    python3 benchmarks/bench_python.py [--runs 40] [--bench-ilqr build/bench/benchmarks/bench_ilqr]
        [--bench-sim build/bench/benchmarks/bench_sim]
"""
import argparse
import math
import os
import statistics
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import finger_lq as fl


def runs_per_second(config, runs, workers):
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(lambda _: fl.run_task(config), range(runs)))
    return runs / (time.perf_counter() - t0)


def per_call_ns(fn, calls=20000):
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter_ns()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter_ns() - t0) / calls)
    return best


def ilqr_solve_ms(engine, reps=15):
    """Median wall time of Ilqr.solve from Python on bench_ilqr's paper problem, and the iterations."""
    deg = math.pi / 180
    x0 = np.r_[np.array([78.41, 28.04, 28.09]) * deg, np.zeros(3)]
    target = np.r_[np.array([60.0, 30.0, 36.8699]) * deg, np.zeros(3)]
    solver = fl.Ilqr(fl.Chain(fl.ChainParams.paper()), fl.QuadraticCost.terminal_and_effort(target, 1e-4), 1e-3,
                     500, engine=engine)
    times, res = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        res = solver.solve(x0)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3, res.iterations


def cpp_ilqr_solve_ms(bench):
    out = subprocess.run([bench, "--explicit", "3", "500"], check=True, capture_output=True, text=True).stdout
    fields = dict(kv.split("=") for kv in out.split())
    return float(fields["solve_ms"]), int(fields["iters"])


def pd_press_policy(chain, surface):
    """bench_sim's PdPress policy in numpy: PD to theta0, plus J_Phi(theta0)^T 0.1 N from step 350 on."""
    theta0 = np.array([60.0, 30.0, math.degrees(math.acos(-0.6)) - 90.0]) * math.pi / 180
    u0 = fl.constraint_jacobian(chain, surface, theta0).T @ np.array([0.1])

    def policy(x, t, k):
        tau = 0.05 * (theta0 - x[:3]) - 0.004 * x[3:]
        return (tau + u0, 1) if k >= 350 else (tau, 0)

    return policy


def simulate_ms(engine, reps=11):
    """Median wall time of simulate() of bench_sim's tapping scenario (0.6 s, 10 substeps) from Python,
    and of the policy's 600 calls alone (what Python adds that the C++ benchmark's inlined policy does not)."""
    chain, surface = fl.Chain(fl.ChainParams.paper()), fl.Constraint.paper_surface()
    x0 = np.r_[np.array([78.41, 28.04, 28.09]) * math.pi / 180, np.zeros(3)]
    policy = pd_press_policy(chain, surface)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fl.simulate(chain, surface, x0, policy, engine=engine)
        times.append(time.perf_counter() - t0)
    calls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for k in range(600):
            policy(x0, k * 1e-3, k)
        calls.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3, statistics.median(calls) * 1e3


def cpp_simulate_ms(bench):
    out = subprocess.run([bench], check=True, capture_output=True, text=True).stdout
    row = next(line for line in out.splitlines() if line.startswith("| tapping (free, impact, contact)"))
    return float(row.split("|")[4])


def task_laws():
    """The laws of run_task's simulation for the paper's task without the clearance penalty (Python's Ilqr has none),
    as native policies, built as python/tests/test_native_policy.py's task_laws (which checks that they give run_task's
    series bit for bit) and bench_sim's task_laws_scenario build them: eq. 54 over the steps from t_switch, the plan of
    eq. 53 over the steps to t_contact, a SwitchedPolicy of the two at t_switch."""
    cfg = fl.TaskConfig.paper()
    _, theta_start, _, theta0 = cfg.__getstate__()  # the angles in radians as the task holds them
    chain, surface = fl.Chain(cfg.chain), fl.Constraint.line(cfg.surface_normal, cfg.surface_offset)
    k_switch, k_contact, steps = (int(round(t / cfg.dt)) for t in (cfg.t_switch, cfg.t_contact, cfg.t_final))
    lq = fl.ConstrainedLqSettings.paper(3, 1, cfg.dt, steps - k_switch)
    lq.P, lq.R, lq.Qf = cfg.dt * cfg.contact_r1 * np.eye(1), cfg.dt * cfg.contact_r2 * np.eye(3), cfg.contact_qf * np.eye(6)
    lq.discretisation, lq.lambda_ref = cfg.contact_discretisation, np.array([cfg.lambda_ref])
    design = fl.design_constrained_lq(chain, surface, theta0, np.array([cfg.lambda0]), lq)
    settings = fl.IlqrSettings()
    settings.mode, settings.max_iterations = cfg.free_mode, cfg.free_max_iterations
    x0 = np.r_[theta_start, np.zeros(3)]
    cost = fl.QuadraticCost.terminal_and_effort(design.linearisation.x0, cfg.free_r, cfg.free_qf)
    plan = fl.Ilqr(chain, cost, cfg.dt, k_contact, settings).solve(x0)
    policy = fl.SwitchedPolicy(fl.IlqrPolicy(plan), fl.ConstrainedLqController(design), k_switch,
                               second_offset=k_switch)
    return chain, surface, x0, policy


def native_simulate_ms(laws, reps=11, t_final=0.6):
    """Median wall time of simulate() with the native switched policy (no Python call per step)."""
    chain, surface, x0, policy = laws
    s = fl.SimSettings()
    s.t_final = t_final
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fl.simulate(chain, surface, x0, policy, s)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def task_simulation_stage_ms(reps=11):
    """Median of run_task's own simulation-stage time (timings stages_s.simulation, measured inside the engine),
    the paper's task without the clearance penalty: the same laws in the library's build."""
    cfg = fl.TaskConfig.paper()
    cfg.clearance_weight = 0.0
    return statistics.median(fl.run_task(cfg).timings["stages_s"]["simulation"] for _ in range(reps)) * 1e3


def cpp_task_laws_ms(bench):
    out = subprocess.run([bench], check=True, capture_output=True, text=True).stdout
    row = next(line for line in out.splitlines() if line.startswith("| tapping, task laws"))
    return float(row.split("|")[4])


def best_of_interleaved(measures, rounds=3):
    """The least of `rounds` figures of each measure (None: skipped), taken in interleaved rounds so that
    the machine's load falls on every one alike."""
    figures = {name: [] for name, f in measures.items() if f}
    for _ in range(rounds):
        for name in figures:
            figures[name].append(measures[name]())
    return {name: min(v) for name, v in figures.items()}


def engines_line(what, ms, cpp_label):
    auto, dyn = ms["auto"], ms["dynamic"]
    line = f"{what}: {auto:.2f} ms (fixed-size engine, n = 3), {dyn:.2f} ms (engine='dynamic', {dyn / auto:.2f}x)"
    if "cpp" in ms:
        line += f"; {cpp_label} {ms['cpp']:.2f} ms: Python / C++ = {auto / ms['cpp']:.2f}x"
    return line + " (best of 3 interleaved medians)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--bench-ilqr", help="the bench_ilqr program, for the fixed-size C++ figure in the same run")
    ap.add_argument("--bench-sim", help="the bench_sim program, for the fixed-size C++ simulator figure in the same run")
    a = ap.parse_args()
    iters = ilqr_solve_ms("auto")[1]
    ilqr = best_of_interleaved({"auto": lambda: ilqr_solve_ms("auto")[0],
                                "dynamic": lambda: ilqr_solve_ms("dynamic")[0],
                                "cpp": (lambda: cpp_ilqr_solve_ms(a.bench_ilqr)[0]) if a.bench_ilqr else None})
    print(engines_line(f"Ilqr.solve from Python, paper free phase ({iters} iterations)", ilqr,
                       "fixed-size C++ benchmark"))
    policy_ms = simulate_ms("auto")[1]
    sims = best_of_interleaved({"auto": lambda: simulate_ms("auto")[0],
                                "dynamic": lambda: simulate_ms("dynamic")[0],
                                "cpp": (lambda: cpp_simulate_ms(a.bench_sim)) if a.bench_sim else None})
    print(engines_line("simulate from Python, tapping (0.6 s, 10 substeps, numpy PD policy; its 600 calls alone "
                       f"{policy_ms:.2f} ms)", sims, "fixed-size C++ bench_sim"))
    laws = task_laws()
    native = best_of_interleaved({"native": lambda: native_simulate_ms(laws),
                                  "stage": task_simulation_stage_ms,
                                  "short": lambda: native_simulate_ms(laws, t_final=0.001),
                                  "cpp": (lambda: cpp_task_laws_ms(a.bench_sim)) if a.bench_sim else None})
    line = (f"simulate from Python, tapping under the task's laws as native policies: {native['native']:.2f} ms; "
            f"run_task's simulation stage of the same laws (library build, inside the engine) {native['stage']:.2f} ms; "
            f"a 1-step simulate (fixed cost of the call) {native['short']:.3f} ms")
    if "cpp" in native:
        line += (f"; fixed-size C++ bench_sim (same laws) {native['cpp']:.2f} ms: Python / C++ = "
                 f"{native['native'] / native['cpp']:.2f}x")
    print(line + " (best of 3 interleaved medians)")
    config = fl.TaskConfig.paper()
    fl.run_task(config)  # warm up
    cores = os.cpu_count() or 1
    one = runs_per_second(config, a.runs, 1)
    every = runs_per_second(config, a.runs, cores)
    print(f"paper task, {a.runs} runs: {one:.1f} runs/s on 1 thread, {every:.1f} runs/s on {cores} threads "
          f"({every / one:.2f}x)")
    walls, engine = [], []
    for _ in range(15):
        t0 = time.perf_counter()
        r = fl.run_task(config)
        walls.append(time.perf_counter() - t0)
        engine.append(r.timings["stages_s"]["total"])
    w, e = statistics.median(walls), statistics.median(engine)
    print(f"run_task: {w * 1e3:.2f} ms wall from Python, {e * 1e3:.2f} ms inside the engine: "
          f"overhead {(w - e) * 1e3:.3f} ms ({(w - e) / e:.1%})")
    chain = fl.Chain()
    theta = np.radians([60.0, 30.0, 36.87])
    x, u = np.r_[theta, 0.1, -0.2, 0.3], np.array([0.01, -0.02, 0.005])
    print(f"Chain.mass_matrix from Python: {per_call_ns(lambda: chain.mass_matrix(theta)):.0f} ns per call")
    print(f"free_dynamics from Python: {per_call_ns(lambda: fl.free_dynamics(chain, x, u)):.0f} ns per call")
    print(f"free_dynamics with Jacobians from Python: "
          f"{per_call_ns(lambda: fl.free_dynamics(chain, x, u, True), 5000):.0f} ns per call")


if __name__ == "__main__":
    main()
