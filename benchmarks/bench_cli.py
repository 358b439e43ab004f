#!/usr/bin/env python3
"""The whole `finger_lq --config apps/paper.yaml` as a process: the median wall time of repeated runs
(start-up, YAML, contact design, iLQR, simulation, CSV/JSON writing) and the median of each stage as
the run's timings.json reports it. Figures, not assertions.

    python3 benchmarks/bench_cli.py [--cli PATH] [--config apps/paper.yaml] [--runs 21]
"""
import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # The CLI installed beside this interpreter, not a PATH shim (pyenv's is a shell script that would
    # add its own start-up to every run).
    beside = Path(sys.executable).with_name("finger_lq")
    ap.add_argument("--cli", default=str(beside) if beside.exists() else shutil.which("finger_lq") or "finger_lq")
    ap.add_argument("--config", default=str(ROOT / "apps" / "paper.yaml"))
    ap.add_argument("--runs", type=int, default=21)
    a = ap.parse_args()
    walls, stages = [], {"contact_design": [], "ilqr": [], "simulation": [], "total": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.runs + 1):
            out = Path(tmp) / f"run{i}"
            t0 = time.perf_counter()
            subprocess.run([a.cli, "--config", a.config, "--out", str(out), "--quiet"], check=True)
            wall = time.perf_counter() - t0
            if i == 0:
                continue  # the first run warms the page cache
            walls.append(wall)
            # timings.json since the output files became reproducible; summary.json "time_s" before
            # (so that a previous main's CLI can be measured with this script too).
            timings = out / "timings.json"
            t = (json.loads(timings.read_text())["stages_s"] if timings.exists()
                 else json.loads((out / "summary.json").read_text())["time_s"])
            for k in stages:
                stages[k].append(t[k])
    med = lambda v: 1e3 * statistics.median(v)
    print(f"config {a.config}, {a.runs} runs")
    print("| process wall [ms] | in-process total [ms] | contact design [ms] | iLQR [ms] | simulation [ms] |")
    print("|---|---|---|---|---|")
    print(f"| {med(walls):.1f} (min {1e3 * min(walls):.1f}) | {med(stages['total']):.1f} | "
          f"{med(stages['contact_design']):.2f} | {med(stages['ilqr']):.1f} | {med(stages['simulation']):.1f} |")


if __name__ == "__main__":
    main()
