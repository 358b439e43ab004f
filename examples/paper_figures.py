#!/usr/bin/env python3
"""Reproduces the paper's Figs. 2-4 (and the fingertip path, and a GIF of the tap) from a task file.

    python3 examples/paper_figures.py [apps/paper.yaml] [--out out/figures] [--gif]
"""
import argparse
from pathlib import Path

import finger_lq as fl

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=str(ROOT / "apps" / "paper.yaml"))
    ap.add_argument("--out", default="out/figures")
    ap.add_argument("--gif", action="store_true", help="also write tap.gif (slow motion)")
    a = ap.parse_args(argv)
    result = fl.run_task(fl.load_task(a.config))
    sim = result.summary["simulation"]
    print(f"contact at {sim['contact_time_s'] * 1e3:.1f} ms, final lambda {sim['final_lambda_N']:.4f} N, "
          f"posture error {sim['final_posture_error_deg']:.4f} deg")
    result.write(a.out)
    for path in fl.plot.save_figures(result, a.out):
        print("wrote", path)
    if a.gif:
        print("wrote", fl.plot.animate(result, Path(a.out) / "tap.gif"))
    return result


if __name__ == "__main__":
    main()
