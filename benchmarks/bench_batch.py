#!/usr/bin/env python3
"""Batched model calls from Python (Chain.mass_matrix_batch, coriolis_batch, free_dynamics_batch) per state, for
K states in one call, against the same calls in C++ (`bench_model --batch K`: the fixed-size n = 3 chain looped over
K states, each result stored into an output array) in the same run. Issue 17's must-show: per state within 2x of
the C++ call for K = 10000.

Both sides draw their states from the same distribution (theta uniform in +/- pi, thetadot in +/- 5 rad/s, the
torques in +/- 0.5 N m; the paper's finger): random angles cost the trigonometry ~40 ns more per state than
bench_model's one fixed state (0.1 .. 0.6 rad), so the per-call table of BENCHMARKS.md "Model" is not the like
for like figure. Each round times every batched call (the median of 7 calls) and then runs bench_model once (the
median of its own 7 batches); three rounds, interleaved, and the best round of each side is reported, so that a load
spike on this shared machine hits both sides alike. bench_model is the -march=native header-only build, the
package the generic x86-64 one. Figures only.

    python3 benchmarks/bench_batch.py --bench-model build/bench/benchmarks/bench_model [--k 10000]
"""
import argparse
import statistics
import subprocess
import time

import numpy as np

import finger_lq as fl


def batched_ns_per_state(fn, k, calls=7):
    times = []
    for _ in range(calls):
        t0 = time.perf_counter_ns()
        fn()
        times.append(time.perf_counter_ns() - t0)
    return statistics.median(times) / k


def cpp_per_state_ns(bench, k):
    """`bench_model --batch K`: {M, C, F, FJ} in ns per state."""
    out = subprocess.run([bench, "--batch", str(k)], check=True, capture_output=True, text=True).stdout
    fields = dict(kv.split("=") for kv in out.split())
    return {key: float(fields[f"{key}_ns"]) for key in ("M", "C", "F", "FJ")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bench-model", required=True, help="the bench_model program (build/bench/benchmarks/bench_model)")
    ap.add_argument("--k", type=int, default=10000, help="states per batched call (default 10000)")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    rng = np.random.default_rng(1)
    chain = fl.Chain(fl.ChainParams.paper())
    x = np.column_stack([rng.uniform(-np.pi, np.pi, (a.k, 3)), rng.uniform(-5, 5, (a.k, 3))])
    u = rng.uniform(-0.5, 0.5, (a.k, 3))
    calls = {
        "M": lambda: chain.mass_matrix_batch(x),
        "C": lambda: chain.coriolis_batch(x),
        "F": lambda: fl.free_dynamics_batch(chain, x, u),
        "FJ": lambda: fl.free_dynamics_batch(chain, x, u, jacobians=True),
    }
    names = {"M": "Chain.mass_matrix_batch", "C": "Chain.coriolis_batch", "F": "free_dynamics_batch",
             "FJ": "free_dynamics_batch(jacobians=True)"}
    py = {key: float("inf") for key in calls}
    cpp = {key: float("inf") for key in calls}
    for _ in range(a.rounds):
        for key, fn in calls.items():
            py[key] = min(py[key], batched_ns_per_state(fn, a.k))
        for key, ns in cpp_per_state_ns(a.bench_model, a.k).items():
            cpp[key] = min(cpp[key], ns)
    print(f"| call (K = {a.k}) | from Python, per state [ns] | C++ (bench_model --batch, n=3 fixed), per state [ns] | ratio |")
    print("|---|---|---|---|")
    for key in calls:
        print(f"| {names[key]} | {py[key]:.0f} | {cpp[key]:.0f} | {py[key] / cpp[key]:.2f}x |")


if __name__ == "__main__":
    main()
