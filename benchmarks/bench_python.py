#!/usr/bin/env python3
"""The paper's task from Python: runs per second on one thread and on every core (run_task releases the
GIL, so threads scale), and the overhead of the Python call: the wall time of run_task against the C++
time of the same run (timings stages_s.total, measured inside the engine), and the per-call cost of small
calls (Chain.mass_matrix, free_dynamics) whose C++ cost BENCHMARKS.md's Model table gives. Figures only.

    python3 benchmarks/bench_python.py [--runs 40]
"""
import argparse
import os
import statistics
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    a = ap.parse_args()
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
