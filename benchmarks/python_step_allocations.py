#!/usr/bin/env python3
"""Heap allocations per simulation step from Python: runs this script again under a malloc-counting shim
(LD_PRELOAD, compiled here with cc: every malloc, calloc and realloc of the process, C++ operator new included,
counts), then counts what simulate() allocates for a run of K and of 2K steps, with a native policy (the task's
switched iLQR / eq. 24 laws) and with a Python callable. A step that allocated would add K allocations to the
longer run; the fixed part of a call (the trajectory, the result's arrays) is the same for both lengths.
Figures only.

    python3 benchmarks/python_step_allocations.py
"""
import os
import subprocess
import sys
import tempfile

SHIM = r"""
#include <stddef.h>
extern void* __libc_malloc(size_t);
extern void* __libc_calloc(size_t, size_t);
extern void* __libc_realloc(void*, size_t);
static long count;
long allocation_count(void) { return __atomic_load_n(&count, __ATOMIC_RELAXED); }
void* malloc(size_t n) { __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_malloc(n); }
void* calloc(size_t a, size_t b) { __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_calloc(a, b); }
void* realloc(void* p, size_t n) { __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_realloc(p, n); }
"""


def measure(shim):
    import ctypes

    import numpy as np

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_python import task_laws

    import finger_lq as fl

    count = ctypes.CDLL(shim).allocation_count
    count.restype = ctypes.c_long
    chain, surface, x0, native = task_laws()
    python = lambda x, t, k: native(x, t, k)  # noqa: E731  the same laws through the Python protocol

    def allocations(policy, steps):
        s = fl.SimSettings()
        s.t_final = steps * 1e-3
        best = None
        for _ in range(5):  # the least of five: Python's own caches fill on the first calls
            before = count()
            fl.simulate(chain, surface, x0, policy, s)
            made = count() - before
            best = made if best is None else min(best, made)
        return best

    for name, policy in (("native SwitchedPolicy", native), ("Python callable", python)):
        short, long_ = allocations(policy, 300), allocations(policy, 600)
        print(f"{name}: {short} allocations for 300 steps, {long_} for 600: "
              f"{(long_ - short) / 300:.2f} per step")
    del np


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--measure":
        measure(sys.argv[2])
        return
    with tempfile.TemporaryDirectory() as tmp:
        src, lib = os.path.join(tmp, "shim.c"), os.path.join(tmp, "libcount.so")
        with open(src, "w") as f:
            f.write(SHIM)
        subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", lib, src], check=True)
        env = dict(os.environ, LD_PRELOAD=lib)
        subprocess.run([sys.executable, os.path.abspath(__file__), "--measure", lib], check=True, env=env)


if __name__ == "__main__":
    main()
