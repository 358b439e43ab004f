"""The paper's figures from a TaskResult (matplotlib, an optional dependency: ``pip install finger_lq[plot]``).

- :func:`joint_angles`  Fig. 2: theta_i(t) [deg] with theta0 dashed;
- :func:`joint_torques` Fig. 3: tau_i(t) [N m] with the switch and the contact marked;
- :func:`contact_force` Fig. 4: lambda(t) [N] with lambda_ref;
- :func:`fingertip_path`: the fingertip's path, the surface, and a stick figure of the finger at chosen times;
- :func:`animate`: a GIF of the tap;
- :func:`save_figures`: all four as PNG files in a folder (each written whole: temporary name, then rename).

Every plotting function takes an optional ``ax`` and returns it, so the figures compose; the vertical
markers are labelled ``switch`` and ``contact`` (tests read them from the axes).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ._core import Chain

DEG = 180.0 / math.pi


def _pyplot():
    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() not in ("agg", "pdf", "svg"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _axes(ax):
    if ax is not None:
        return ax
    plt = _pyplot()
    _, ax = plt.subplots(figsize=(6.4, 4.0))
    return ax


def _n(result) -> int:
    return result.config.dof


def _mark_events(ax, result):
    """Vertical lines at the switch and at the first contact [ms]."""
    ax.axvline(result.config.t_switch * 1e3, color="0.4", ls=":", lw=1, label="switch")
    tc = result.summary["simulation"]["contact_time_s"]
    if tc is not None:
        ax.axvline(tc * 1e3, color="k", ls="--", lw=1, label="contact")


def _finish_time_plot(ax, result, ylabel, title):
    """The event markers, axis labels, title and legend every time-series figure shares."""
    _mark_events(ax, result)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
    return ax


def joint_angles(result, ax=None):
    """Fig. 2: the joint angles [deg] against time [ms], theta0 dashed."""
    ax = _axes(ax)
    t = result.column("t_s") * 1e3
    theta0 = result.config.theta0_deg
    names = ["MCP", "PIP", "DIP"] if _n(result) == 3 else [f"joint {i + 1}" for i in range(_n(result))]
    for i in range(_n(result)):
        (line,) = ax.plot(t, result.column(f"theta{i + 1}_rad") * DEG, label=f"theta{i + 1} ({names[i]})")
        ax.axhline(theta0[i], color=line.get_color(), ls="--", lw=0.8)
    return _finish_time_plot(ax, result, "joint angle [deg]", "Joint angles (Fig. 2)")


def joint_torques(result, ax=None):
    """Fig. 3: the joint torques [N m] against time [ms], with the switch and the contact marked."""
    ax = _axes(ax)
    t = result.column("t_s") * 1e3
    for i in range(_n(result)):
        ax.step(t, result.column(f"tau{i + 1}_Nm"), where="post", label=f"tau{i + 1}")
    return _finish_time_plot(ax, result, "joint torque [N m]", "Joint torques (Fig. 3)")


def contact_force(result, ax=None):
    """Fig. 4: the contact multiplier lambda [N] against time [ms] (lambda > 0 presses), lambda_ref dashed."""
    ax = _axes(ax)
    t = result.column("t_s") * 1e3
    ax.plot(t, result.column("lambda_N"), label="lambda")
    if result.config.lambda_ref is not None:
        ax.axhline(result.config.lambda_ref, color="C1", ls="--", lw=1, label="lambda_ref")
    pulling = result.column("pulling") > 0
    if pulling.any():
        ax.plot(t[pulling], result.column("lambda_N")[pulling], "rx", label="pulling")
    return _finish_time_plot(ax, result, "contact force lambda [N]", "Contact force (Fig. 4)")


def _theta_at(result, t: float) -> np.ndarray:
    ts = result.column("t_s")
    i = int(np.clip(np.searchsorted(ts, t), 0, len(ts) - 1))
    return np.array([result.column(f"theta{j + 1}_rad")[i] for j in range(_n(result))])


def _surface_segment(result, tips: np.ndarray):
    """Two points of the surface line {p : n.p = offset} spanning the fingertip's range."""
    n = np.asarray(result.config.surface_normal, dtype=float)
    n = n / np.linalg.norm(n)
    off = result.config.surface_offset / np.linalg.norm(result.config.surface_normal)
    p0 = n * off
    tangent = np.array([-n[1], n[0]])
    span = np.ptp(tips @ tangent) + 0.05
    centre = (tips @ tangent).mean()
    return np.array([p0 + (centre - span) * tangent, p0 + (centre + span) * tangent])


def fingertip_path(result, ax=None, times=(0.0, 0.2, 0.35, 0.5, 0.6)):
    """The fingertip's path [mm], the surface, and the finger as a stick figure at `times` [s]."""
    ax = _axes(ax)
    tips = np.column_stack([result.column("tip_x_m"), result.column("tip_y_m")])
    ax.plot(tips[:, 0] * 1e3, tips[:, 1] * 1e3, color="C0", label="fingertip path")
    seg = _surface_segment(result, tips) * 1e3
    ax.plot(seg[:, 0], seg[:, 1], color="k", lw=2, label="surface")
    chain = Chain(result.config.chain)
    for j, t in enumerate(times):
        pts = chain.joint_positions(_theta_at(result, t)) * 1e3
        ax.plot(pts[0], pts[1], "o-", color=f"C{(j + 1) % 10}", lw=1.5, ms=3, label=f"t = {t * 1e3:.0f} ms")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title("Fingertip path and finger postures")
    ax.legend(loc="best", fontsize="x-small")
    return ax


def animate(result, path, fps: int = 25, speed: float = 0.25):
    """Writes a GIF of the tap to `path` (`speed` < 1 is slow motion). Returns the path."""
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    tips = np.column_stack([result.column("tip_x_m"), result.column("tip_y_m")]) * 1e3
    chain = Chain(result.config.chain)
    all_pts = chain.joint_positions(_theta_at(result, 0.0)) * 1e3
    seg = _surface_segment(result, tips / 1e3) * 1e3
    ax.plot(seg[:, 0], seg[:, 1], "k", lw=2)
    ax.set_xlim(min(tips[:, 0].min(), all_pts[0].min(), 0) - 20, max(tips[:, 0].max(), 0) + 20)
    ax.set_ylim(min(all_pts[1].min(), tips[:, 1].min()) - 20, max(tips[:, 1].max(), all_pts[1].max()) + 20)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    (finger,) = ax.plot([], [], "o-", lw=2)
    (trail,) = ax.plot([], [], "C0", lw=1)
    label = ax.set_title("")
    t_end = result.config.t_final
    frames = max(2, int(t_end / speed * fps))
    ts = result.column("t_s")

    def draw(f):
        t = t_end * f / (frames - 1)
        pts = chain.joint_positions(_theta_at(result, t)) * 1e3
        finger.set_data(pts[0], pts[1])
        k = np.searchsorted(ts, t)
        trail.set_data(tips[: k + 1, 0], tips[: k + 1, 1])
        label.set_text(f"t = {t * 1e3:5.1f} ms")
        return finger, trail, label

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.gif")
    anim.save(tmp, writer=PillowWriter(fps=fps))
    os.replace(tmp, path)
    plt.close(fig)
    return path


FIGURES = {
    "fig2_joint_angles.png": joint_angles,
    "fig3_joint_torques.png": joint_torques,
    "fig4_contact_force.png": contact_force,
    "fingertip_path.png": fingertip_path,
}


def save_figures(result, folder, dpi: int = 120):
    """Writes the four figures as PNG files into `folder` (created if needed). Returns their paths."""
    plt = _pyplot()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in FIGURES.items():
        ax = draw(result)
        fig = ax.figure
        fig.tight_layout()
        path = folder / name
        tmp = path.with_name(path.name + ".tmp.png")
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
        plt.close(fig)
        paths.append(path)
    return paths
