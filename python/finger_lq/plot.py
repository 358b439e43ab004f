"""The paper's figures from a TaskResult (matplotlib, an optional dependency: ``pip install finger_lq[plot]``).

- :func:`joint_angles`  Fig. 2: theta_i(t) [deg] with theta0 dashed;
- :func:`joint_torques` Fig. 3: tau_i(t) [N m] with the switch and the contact marked;
- :func:`contact_force` Fig. 4: lambda(t) [N] with lambda_ref;
- :func:`fingertip_path`: the fingertip's path, the surface, and a stick figure of the finger at chosen times;
- :func:`force_vector` (with friction, ``surface.friction > 0``): the force's direction [deg from the normal]
  and magnitude [N] against time, the reference and the friction cone's edges dashed;
- :func:`force_arrows` (with friction): the finger at the end, the surface, and the force the fingertip applies
  as arrows along the contact, with the reference and the cone;
- :func:`animate`: a GIF of the tap;
- :func:`save_figures`: all four as PNG files in a folder (each written whole: temporary name, then rename);
- :func:`load_result`: a run's output folder (series.csv, summary.json, task.yaml) as a result these
  functions draw, so ``python -m finger_lq plot DIR`` (and ``finger_lq --plot``) draws from the files.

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

    # Without a display an interactive backend cannot open a window: draw to files (Agg). A module://
    # backend (Jupyter's inline one) needs no display, and switching it off would hide the figures.
    backend = matplotlib.get_backend().lower()
    if not os.environ.get("DISPLAY") and backend not in ("agg", "pdf", "svg") and not backend.startswith("module://"):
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


def _force_target(result):
    """(magnitude [N], direction [deg]) of the force the contact phase holds (lambda_ref, else lambda0)."""
    c = result.config
    return (c.lambda_ref if c.lambda_ref is not None else c.lambda0), c.force_angle_deg


def force_vector(result, axes=None):
    """With friction: the force (lambda_n, lambda_t) in the surface frame as its direction [deg from the normal] and
    magnitude [N] against time [ms] while in contact, the reference dashed, the cone's edges +/- atan(mu) dotted and
    the slipping samples marked. Returns the two axes."""
    if "lambda_t_N" not in result.columns:
        raise ValueError("force_vector: the run has no friction (surface.friction 0: the force is along the normal)")
    if axes is None:
        _, axes = _pyplot().subplots(2, 1, sharex=True, figsize=(6.4, 5.6))
    t = result.column("t_s") * 1e3
    ln, lt, mode = result.column("lambda_N"), result.column("lambda_t_N"), result.column("contact_mode")
    touching, slipping = mode > 0, mode == 2
    angle, magnitude = np.degrees(np.arctan2(lt, ln)), np.hypot(ln, lt)
    ref_mag, ref_angle = _force_target(result)
    cone = math.degrees(math.atan(result.config.friction))
    axes[0].plot(t[touching], angle[touching], color="C0", label="direction")
    axes[0].axhline(ref_angle, color="C1", ls="--", lw=1, label="reference")
    for edge in (cone, -cone):
        axes[0].axhline(edge, color="0.5", ls=":", lw=1, label="cone" if edge > 0 else None)
    axes[1].plot(t[touching], magnitude[touching], color="C0", label="|lambda|")
    axes[1].axhline(ref_mag, color="C1", ls="--", lw=1, label="reference")
    if slipping.any():
        axes[0].plot(t[slipping], angle[slipping], "rx", ms=4, label="slipping")
        axes[1].plot(t[slipping], magnitude[slipping], "rx", ms=4, label="slipping")
    for ax, label, title in ((axes[0], "force direction [deg from the normal]", "Force direction"),
                             (axes[1], "force magnitude [N]", "Force magnitude")):
        _mark_events(ax, result)
        ax.set_ylabel(label)
        ax.set_title(title)
        ax.legend(loc="best", fontsize="small")
    axes[1].set_xlabel("time [ms]")
    return axes


def force_arrows(result, ax=None, every: int = 20):
    """With friction: the finger at t_final, the surface, the fingertip's path in contact and the force the fingertip
    applies on the surface as arrows every `every` contact samples (to scale: 10 mm per 0.1 N), with the reference
    force and the friction cone's edges at the final contact point."""
    if "lambda_t_N" not in result.columns:
        raise ValueError("force_arrows: the run has no friction (surface.friction 0: the force is along the normal)")
    ax = _axes(ax)
    scale = 0.1  # m per N: 10 mm per 0.1 N
    tips = np.column_stack([result.column("tip_x_m"), result.column("tip_y_m")])
    force = np.column_stack([result.column("force_x_N"), result.column("force_y_N")])
    touching = np.flatnonzero(result.column("contact_mode") > 0)
    seg = _surface_segment(result, tips[touching] if touching.size else tips) * 1e3
    ax.plot(seg[:, 0], seg[:, 1], color="k", lw=2, label="surface")
    chain = Chain(result.config.chain)
    pts = chain.joint_positions(_theta_at(result, result.config.t_final)) * 1e3
    ax.plot(pts[0], pts[1], "o-", color="0.3", lw=1.5, ms=3, label=f"finger at {result.config.t_final * 1e3:.0f} ms")
    if touching.size:
        ax.plot(tips[touching, 0] * 1e3, tips[touching, 1] * 1e3, color="C0", lw=1, label="fingertip in contact")
        pick = touching[::max(1, every)]
        ax.quiver(tips[pick, 0] * 1e3, tips[pick, 1] * 1e3, force[pick, 0] * scale * 1e3, force[pick, 1] * scale * 1e3,
                  angles="xy", scale_units="xy", scale=1, color="C0", width=0.004, label="force")
        n = np.asarray(result.config.surface_normal, dtype=float)
        n = n / np.linalg.norm(n)
        tangent = np.array([-n[1], n[0]])
        ref_mag, ref_angle = _force_target(result)
        a = math.radians(ref_angle)
        ref = ref_mag * (math.cos(a) * n + math.sin(a) * tangent)
        p = tips[touching[-1]] * 1e3
        ax.quiver([p[0]], [p[1]], [ref[0] * scale * 1e3], [ref[1] * scale * 1e3], angles="xy", scale_units="xy",
                  scale=1, color="C1", width=0.004, label="reference")
        cone = math.atan(result.config.friction)
        for edge in (cone, -cone):
            d = ref_mag * (math.cos(edge) * n + math.sin(edge) * tangent) * scale * 1e3 * 1.2
            ax.plot([p[0], p[0] + d[0]], [p[1], p[1] + d[1]], color="0.5", ls=":", lw=1,
                    label="cone" if edge > 0 else None)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title("Fingertip force (arrows: 10 mm per 0.1 N)")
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
    remove_stale_temporaries(path.parent)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.gif")  # hidden until whole
    try:
        anim.save(tmp, writer=PillowWriter(fps=fps))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    plt.close(fig)
    return path


FIGURES = {
    "fig2_joint_angles.png": joint_angles,
    "fig3_joint_torques.png": joint_torques,
    "fig4_contact_force.png": contact_force,
    "fingertip_path.png": fingertip_path,
}
#: Drawn as well for a run with friction (its series has lambda_t_N and contact_mode).
FRICTION_FIGURES = {
    "force_vector.png": force_vector,
    "force_arrows.png": force_arrows,
}


def remove_stale_temporaries(folder) -> None:
    """Removes the hidden ".<figure>.<pid>.tmp.png|gif" files that a killed plotter left in `folder`
    (a plotter still running, whose pid is alive, keeps its own)."""
    for p in Path(folder).glob(".*.tmp.*"):
        parts = p.name.split(".")
        if len(parts) < 5 or parts[-2] != "tmp" or parts[-1] not in ("png", "gif") or not parts[-3].isdigit():
            continue
        pid = int(parts[-3])
        try:
            os.kill(pid, 0)
            alive = pid != os.getpid()
        except ProcessLookupError:
            alive = False
        except PermissionError:
            alive = True
        if not alive:
            p.unlink(missing_ok=True)


def save_atomic(fig, path, dpi: int = 120) -> Path:
    """Saves `fig` to `path`, whole or not at all: drawn under a hidden temporary name, then renamed."""
    path = Path(path)
    remove_stale_temporaries(path.parent)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def save_figures(result, folder, dpi: int = 120):
    """Writes the four figures (six with friction) as PNG files into `folder` (created if needed). Returns their
    paths."""
    plt = _pyplot()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    figures = dict(FIGURES)
    if "lambda_t_N" in result.columns:  # with friction: the force vector's figures too
        figures.update(FRICTION_FIGURES)
    for name, draw in figures.items():
        ax = draw(result)
        fig = (ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax).figure
        fig.tight_layout()
        path = save_atomic(fig, folder / name, dpi=dpi)
        plt.close(fig)
        paths.append(path)
    return paths


class SavedResult:
    """A run read back from its output folder: ``config`` (from task.yaml), ``summary`` (summary.json) and
    ``column(name)`` (series.csv; the phase and controller words as 0/1, as TaskResult gives them)."""

    _WORDS = {"free": 0.0, "contact": 1.0, "ilqr": 0.0, "contact_lq": 1.0}

    def __init__(self, folder):
        import json

        from ._core import load_task

        folder = Path(folder)
        for name in ("series.csv", "summary.json", "task.yaml"):
            if not (folder / name).is_file():
                raise ValueError(f"{folder}: no {name} (expected the output folder of a finger_lq run)")
        self.config = load_task(str(folder / "task.yaml"))
        self.summary = json.loads((folder / "summary.json").read_text())
        lines = (folder / "series.csv").read_text().splitlines()
        self.columns = lines[0].split(",")
        rows = [[self._WORDS[v] if v in self._WORDS else float(v) for v in line.split(",")] for line in lines[1:]]
        self.series = np.array(rows, dtype=float).reshape(len(rows), len(self.columns))

    def column(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise ValueError(f"series.csv has no column '{name}'")
        return self.series[:, self.columns.index(name)]


def load_result(folder) -> SavedResult:
    """The output folder of a run (the CLI's or TaskResult.write's) as a result the plotting functions take."""
    return SavedResult(folder)


def main(argv=None) -> int:
    """``python -m finger_lq plot DIR [--gif]``: draws the figures of the run in DIR as PNG files beside its CSV."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m finger_lq plot", description=main.__doc__)
    ap.add_argument("folder", help="output folder of a finger_lq run")
    ap.add_argument("--gif", action="store_true", help="also write tap.gif (slower)")
    ap.add_argument("--dpi", type=int, default=120)
    a = ap.parse_args(argv)
    try:
        result = load_result(a.folder)
        paths = save_figures(result, a.folder, dpi=a.dpi)
        if a.gif:
            paths.append(animate(result, Path(a.folder) / "tap.gif"))
    except ImportError as e:
        print(f"finger_lq.plot: matplotlib is needed for the figures (pip install finger_lq[plot]): {e}", file=sys.stderr)
        return 1
    except (ValueError, OSError) as e:
        print(f"finger_lq.plot: {e}", file=sys.stderr)
        return 1
    except (KeyError, TypeError, IndexError) as e:  # a hand-edited summary.json or series.csv
        print(f"finger_lq.plot: the run in {a.folder} is not a finger_lq output as written "
              f"(missing or malformed {e!s}); rerun the task", file=sys.stderr)
        return 1
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
