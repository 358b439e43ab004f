#!/usr/bin/env python3
"""Several CLIs (or configs) as processes, interleaved run by run (A B C A B C ...), so that a shared, noisy
machine weighs on each alike: medians (minima) of the process wall time, of the child's CPU time (user + sys from
os.wait4: less sensitive to other load than the wall) and of the stages each run's timings.json reports.
Figures, not assertions.

    python3 benchmarks/bench_cli_interleaved.py --runs 21 \\
        --case main /path/to/main/finger_lq /path/to/main/apps/paper.yaml \\
        --case this build/h/apps/finger_lq apps/paper.yaml
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", nargs=3, action="append", metavar=("NAME", "CLI", "CONFIG"), required=True)
    ap.add_argument("--runs", type=int, default=21)
    a = ap.parse_args()
    keys = ("wall", "cpu", "total", "ilqr", "simulation")
    res = {name: {k: [] for k in keys} for name, _, _ in a.case}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.runs + 1):  # the first round warms the page cache
            for j, (name, cli, cfg) in enumerate(a.case):
                out = Path(tmp) / f"run{i}_{j}"
                t0 = time.perf_counter()
                p = subprocess.Popen([cli, "--config", cfg, "--out", str(out), "--quiet"])
                _, status, ru = os.wait4(p.pid, 0)
                wall = time.perf_counter() - t0
                if status != 0:
                    raise SystemExit(f"{name}: exit status {status}")
                if i == 0:
                    continue
                t = json.loads((out / "timings.json").read_text())["stages_s"]
                r = res[name]
                r["wall"].append(wall)
                r["cpu"].append(ru.ru_utime + ru.ru_stime)
                for k in ("total", "ilqr", "simulation"):
                    r[k].append(t[k])
    print(f"{a.runs} interleaved runs each, load average at the end {os.getloadavg()[0]:.2f}; median (min) [ms]")
    print("| case | process wall | process CPU | in-process total | iLQR | simulation |")
    print("|---|---|---|---|---|---|")
    for name, r in res.items():
        cells = " | ".join(f"{1e3 * statistics.median(r[k]):.1f} ({1e3 * min(r[k]):.1f})" for k in keys)
        print(f"| {name} | {cells} |")


if __name__ == "__main__":
    main()
