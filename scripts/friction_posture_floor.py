#!/usr/bin/env python3
"""Why the friction task ends off theta0 (issue 19): the posture over the last 50 ms and the floor of the stick point.

    finger_lq --config apps/paper_friction.yaml --out DIR && python3 scripts/friction_posture_floor.py DIR/series.csv

For the paper's 3-link finger (apps/paper.yaml's lengths and theta0). Once stuck, the fingertip is pinned at the
point p_c where the slide stopped: the postures the finger can still take are the curve tip(theta) = p_c, and if
p_c is not tip(theta0) no controller reaches theta0. To first order the posture error splits into
J^+ (p_c - tip(theta0)) (across the curve: fixed by where it stuck) and a multiple of the curve's tangent
(null(J): the part the contact design regulates). The smallest max-joint error on the curve is the floor.
"""
import csv
import math
import sys

import numpy as np

L = np.array([0.06, 0.06, 0.05])
THETA0 = np.radians([60.0, 30.0, 36.86989764584401])


def tip(th):
    a = np.cumsum(th)
    return np.array([np.sum(L * np.cos(a)), np.sum(L * np.sin(a))])


def jacobian(th):
    a = np.cumsum(th)
    return np.array([[-np.sum(L[i:] * np.sin(a[i:])) for i in range(3)],
                     [np.sum(L[i:] * np.cos(a[i:])) for i in range(3)]])


def main(path):
    rows = list(csv.reader(open(path)))
    head, body = rows[0], rows[1:]
    col = {k: i for i, k in enumerate(head)}
    t = np.array([float(r[col["t_s"]]) for r in body])
    th = np.array([[float(r[col[f"theta{j}_rad"]]) for j in (1, 2, 3)] for r in body])
    p = np.array([[float(r[col["tip_x_m"]]), float(r[col["tip_y_m"]])] for r in body])
    err = np.degrees(np.abs(th - THETA0)).max(axis=1)
    print("t [s]   max |theta - theta0| [deg]")
    for tt in (0.55, 0.56, 0.57, 0.58, 0.59, 0.595, 0.599, 0.6):
        i = int(np.argmin(np.abs(t - tt)))
        print(f"{t[i]:.3f}   {err[i]:.5f}")
    dp = p[-1] - tip(THETA0)
    J = jacobian(THETA0)
    across = np.linalg.pinv(J) @ dp
    null = np.linalg.svd(J)[2][2]
    d = th[-1] - THETA0
    a = np.linspace(-2e-3, 2e-3, 400001)
    floor = np.degrees(np.abs(across[None, :] + a[:, None] * null[None, :]).max(axis=1).min())
    print(f"stick point - tip(theta0): {dp[0] * 1e6:.2f}, {dp[1] * 1e6:.2f} um")
    print(f"final error {err[-1]:.5f} deg = across the curve J^+ dp (max {np.degrees(np.abs(across).max()):.5f} deg)"
          f" + along it {math.degrees(d @ null):+.5f} deg x null(J)")
    print(f"floor (smallest max-joint error on the curve tip = p_c): {floor:.5f} deg")


if __name__ == "__main__":
    main(sys.argv[1])
