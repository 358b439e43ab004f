#!/usr/bin/env python3
"""Peak memory of the whole CLI against the number of steps N: a 12-link uniform chain (model.preset
uniform, n = 12) with dt = 1 ms and the free phase's horizon t_contact = N dt, run as a process for
each N; the peak resident set of that process (wait4's ru_maxrss) is the figure. Memory should be
linear in N: the script fits peak = a + b N and prints b (bytes per step) and the worst relative
misfit. Figures, not assertions; the iLQR is held to a few iterations, since memory, not the optimum,
is measured (each iteration reuses the same workspace).

    python3 benchmarks/bench_memory.py [--cli PATH] [--steps 1000 10000 30000 100000] [--iterations 2]
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CONFIG = """model: {{preset: uniform, n: 12}}
start: {{theta_deg: [{start}], thetadot_deg_s: [{rest}]}}
contact_phase: {{theta0_deg: [{theta0}], project_theta0: true}}
timing: {{dt: 0.001, t_contact: {t_contact}, t_switch: {t_switch}, t_final: {t_final}, substeps: 2}}
free_phase: {{max_iterations: {iterations}, clearance_weight: 0}}
"""


def peak_rss(cli, config, out):
    """Runs the CLI once; returns (peak RSS in bytes, wall seconds, exit code)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([cli, "--config", str(config), "--out", str(out), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode().strip()
    if proc.returncode not in (0, 3):  # 3: iteration limit, results written (expected here)
        raise SystemExit(f"finger_lq failed ({proc.returncode}): {err}")
    return usage.ru_maxrss * 1024, wall, proc.returncode


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # The CLI installed beside this interpreter, not a PATH shim (pyenv's is a shell script that would
    # add its own start-up to every run).
    beside = Path(sys.executable).with_name("finger_lq")
    ap.add_argument("--cli", default=str(beside) if beside.exists() else shutil.which("finger_lq") or "finger_lq")
    ap.add_argument("--steps", type=int, nargs="+", default=[1000, 10000, 30000, 100000])
    ap.add_argument("--iterations", type=int, default=2)
    a = ap.parse_args()
    # A 12-link finger raised to ~100-155 deg (all of it on the free side x < 0) that swings down until
    # its tip is on the surface x = 0: the contact posture (85 deg, then 1 deg per joint) is projected
    # onto it (project_theta0).
    start = ", ".join(["100"] + ["5"] * 11)
    theta0 = ", ".join(["85"] + ["1"] * 11)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n_steps in a.steps:
            t_contact = n_steps * 0.001
            cfg = Path(tmp) / f"n{n_steps}.yaml"
            cfg.write_text(CONFIG.format(start=start, rest=", ".join(["0"] * 12), theta0=theta0, t_contact=f"{t_contact:.3f}",
                                         t_switch=f"{t_contact - 0.05:.3f}", t_final=f"{t_contact + 0.1:.3f}",
                                         iterations=a.iterations))
            rss, wall, code = peak_rss(a.cli, cfg, Path(tmp) / f"out{n_steps}")
            series = (Path(tmp) / f"out{n_steps}" / "series.csv").stat().st_size
            rows.append((n_steps, rss, wall, code, series))
            shutil.rmtree(Path(tmp) / f"out{n_steps}")
    # Least-squares line through (N, peak).
    xs, ys = [r[0] for r in rows], [r[1] for r in rows]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    a0 = my - b * mx
    print("12-link uniform chain, dt = 1 ms, free-phase steps N (task steps N + 100), iLQR held to "
          f"{a.iterations} iterations")
    print(f"{'N':>8} {'peak RSS MiB':>13} {'wall s':>8} {'exit':>5} {'series.csv MiB':>15} {'fit misfit':>11}")
    for n_steps, rss, wall, code, series in rows:
        fit = a0 + b * n_steps
        print(f"{n_steps:>8} {rss / 2**20:>13.1f} {wall:>8.2f} {code:>5} {series / 2**20:>15.1f} {(rss - fit) / rss:>+11.1%}")
    print(f"fit: peak = {a0 / 2**20:.1f} MiB + {b / 1024:.2f} KiB per step")


if __name__ == "__main__":
    main()
