#!/usr/bin/env python3
"""The paper's task from Python: runs per second on one thread and on every core (run_task releases the
GIL, so threads scale), and the overhead of the Python call: the wall time of run_task against the C++
time of the same run (timings stages_s.total, measured inside the engine), and the per-call cost of small
calls (Chain.mass_matrix, free_dynamics) whose C++ cost BENCHMARKS.md's Model table gives; and Ilqr.solve on
the paper's free phase (explicit Euler, r = 1e-4, N = 500, from zero torque: bench_ilqr's problem) with the
engine Python picks for n = 3 (fixed-size) and with the run-time-sized one, against the fixed-size C++
benchmark in the same run when its path is given. Figures only.

    python3 benchmarks/bench_python.py [--runs 40] [--bench-ilqr build/bench/benchmarks/bench_ilqr]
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--bench-ilqr", help="the bench_ilqr program, for the fixed-size C++ figure in the same run")
    a = ap.parse_args()
    # Interleaved rounds, so that the machine's load falls on every engine alike.
    rounds = {"auto": [], "dynamic": [], "cpp": []}
    for _ in range(3):
        for engine in ("auto", "dynamic"):
            ms, iters = ilqr_solve_ms(engine)
            rounds[engine].append(ms)
        if a.bench_ilqr:
            rounds["cpp"].append(cpp_ilqr_solve_ms(a.bench_ilqr)[0])
    auto, dyn = min(rounds["auto"]), min(rounds["dynamic"])
    line = (f"Ilqr.solve from Python, paper free phase ({iters} iterations): {auto:.2f} ms (fixed-size engine, "
            f"n = 3), {dyn:.2f} ms (engine='dynamic', {dyn / auto:.2f}x)")
    if rounds["cpp"]:
        cpp = min(rounds["cpp"])
        line += f"; fixed-size C++ benchmark {cpp:.2f} ms: Python / C++ = {auto / cpp:.2f}x"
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
