"""Studies over many tasks: the switching-time sweep (how long before contact to switch controllers) and
the surface-uncertainty Monte Carlo.

Each study runs tasks in parallel threads (``run_task`` releases the GIL, so threads use every core), or
on a Dask cluster (``scheduler="tcp://host:8786"``, or a ``distributed.Client``), writes one CSV row per
task as soon as it finishes (appended, flushed and fsync'd: a sweep stopped halfway loses nothing), and on
a re-run skips the rows already in the CSV (resumable). Results do not depend on the number of workers,
where they run or the order of completion: the rows are sorted by their key when read back.

As a command (``finger_lq-study`` or ``python -m finger_lq.studies``)::

    finger_lq-study switching-time [--config apps/paper.yaml] [--out DIR] [--workers N] [--scheduler ADDRESS]
    finger_lq-study surface-uncertainty [--samples 200] [--seed 1] [--offset-mm 3] [--start-sigma-deg 2] ...
    finger_lq-study surface-strategies [--samples 200] [--seed 1] ...  (issue 15's strategies on those samples)
    finger_lq-study force-direction [--config apps/paper.yaml] [--out DIR]
    finger_lq-study neuromuscular [--config apps/paper.yaml] [--out DIR]  (the sweep across lags and delays)

each writes its CSV and its plot (PNG) into DIR.
"""
from __future__ import annotations

import copy
import csv
import functools
import math
import os
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from ._core import TaskConfig, run_task

# Human figures for the switch before contact (ms): see README "Switching-time study".
HUMAN_MARKERS_MS = {
    "neuromuscular-lag optimum (~30 ms)": 30.0,
    "EMG switch (~65 ms)": 65.0,
    "transition onset (115-120 ms)": 117.5,
}

SWEEP_COLUMNS = [
    "lead_ms", "t_switch_s", "ok", "contact_time_s", "contact_after_switch_ms", "impact_impulse_Ns",
    "peak_lambda_N", "final_lambda_N", "force_direction_error_deg", "lambda_rise_time_s",
    "torque_jump_at_switch_Nm", "final_posture_error_deg", "pulling_samples", "success",
]


def _force_direction_error_deg(result) -> float:
    """Angle between the contact force just after touchdown and its reference direction [deg] (NaN: no contact):
    the surface normal, turned by contact_phase.force_angle_deg towards the tangent (friction; 0 on the
    frictionless line, where the force lies along the normal by construction)."""
    phase = result.column("phase")
    idx = np.flatnonzero(phase == 1)
    if idx.size == 0:
        return math.nan
    i = idx[0]
    f = np.array([result.column("force_x_N")[i], result.column("force_y_N")[i]])
    n = np.asarray(result.config.surface_normal, dtype=float)
    n = n / np.linalg.norm(n)
    a = math.radians(result.config.force_angle_deg)
    # The tangent is the normal turned by +90 deg (contact_phase.force_angle_deg's convention).
    ref = math.cos(a) * n + math.sin(a) * np.array([-n[1], n[0]])
    if np.linalg.norm(f) == 0:
        return math.nan
    c = float(np.clip(f @ ref / np.linalg.norm(f), -1, 1))
    return math.degrees(math.acos(c))


def _force_ok(result, config: TaskConfig, lambda_tol: float) -> bool:
    """The solvers did their part, lambda ends within lambda_tol of its reference (or of lambda0) and never
    pulls. (Not result.ok: that also asks for the posture within the task's success tolerance, which a
    study weighs with its own tolerances, or not at all.)"""
    sim = result.summary["simulation"]
    solvers_ok = result.summary["free_phase"]["converged"] and sim["status"] == "ok"
    if "friction" in result.summary:
        # With friction the force is a vector: all of it within lambda_tol of the reference vector (as run_task's
        # outcome judges it); final_lambda_N is its normal part alone.
        f = result.summary["friction"]
        if any(v is None for v in f["final_force_N"]):
            return False
        error = float(np.linalg.norm(np.subtract(f["final_force_N"], f["force_ref_N"])))
        return bool(solvers_ok and math.isfinite(error) and error <= lambda_tol and sim["pulling_samples"] == 0)
    final = sim["final_lambda_N"]
    target = config.lambda_ref if config.lambda_ref is not None else config.lambda0
    return bool(solvers_ok and final is not None and math.isfinite(final) and abs(final - target) <= lambda_tol
                and sim["pulling_samples"] == 0)


def switching_row(config: TaskConfig, lead_ms: float, lambda_tol: float = 0.01, posture_tol_deg: float = 0.1):
    """Runs one task with t_switch = t_contact - lead and returns its row (a dict of SWEEP_COLUMNS).
    success: the run is ok, lambda ends within `lambda_tol` of its reference (or of lambda0), the posture
    within `posture_tol_deg`, and the finger never pulls."""
    c = copy.copy(config)
    steps = round(lead_ms * 1e-3 / c.dt)
    c.t_switch = max(0.0, c.t_contact - steps * c.dt)
    r = run_task(c)
    s = r.summary
    sim = s["simulation"]
    nan = math.nan
    num = lambda v: nan if v is None else float(v)  # noqa: E731
    tc = num(sim["contact_time_s"])
    success = _force_ok(r, c, lambda_tol) and num(sim["final_posture_error_deg"]) <= posture_tol_deg
    return {
        "lead_ms": float(lead_ms), "t_switch_s": c.t_switch, "ok": int(r.ok), "contact_time_s": tc,
        "contact_after_switch_ms": (tc - c.t_switch) * 1e3, "impact_impulse_Ns": num(sim["impact_impulse_Ns"]),
        "peak_lambda_N": num(sim["peak_lambda_N"]), "final_lambda_N": num(sim["final_lambda_N"]),
        "force_direction_error_deg": _force_direction_error_deg(r), "lambda_rise_time_s": num(sim["lambda_rise_time_s"]),
        "torque_jump_at_switch_Nm": num(sim["torque_jump_at_switch_Nm"]),
        "final_posture_error_deg": num(sim["final_posture_error_deg"]), "pulling_samples": int(sim["pulling_samples"]),
        "success": int(success),
    }


def _drop_partial_last_line(path: Path):
    """A sweep killed while writing may leave half a row: cut the file back to its last complete line."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def _cell(v):
    """A value as a CSV cell: floats in full precision (repr), a value the task did not define (NaN: a rise time
    without a rise, a final force without contact) as an empty cell, the CSV convention for a missing value, so
    that no "nan" text reaches a result file (pandas and _read_rows read it back as NaN)."""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return v


def _read_rows(path: Path):
    if not path.exists():
        return []
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    # An empty cell is a value the task did not define (no touchdown: no rise time; see _cell).
    return [{k: float(v) if v != "" else math.nan for k, v in row.items()}
            for row in rows if row.get("success") not in (None, "")]


def read_sweep(path, columns=SWEEP_COLUMNS, key="lead_ms") -> dict:
    """A study CSV as a dict of numpy arrays, sorted by its key column."""
    rows = sorted(_read_rows(Path(path)), key=lambda r: r[key])
    return {k: np.array([r[k] for r in rows]) for k in columns}


def _progress_bar(total: int, label: str, enabled: bool):
    """A tqdm bar on stderr (None when disabled or there is nothing to do)."""
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    # Redrawn at most every 5 s when stderr is a file or a pipe (a log), not 10 times a second.
    interval = 0.1 if sys.stderr.isatty() else 5.0
    return tqdm(total=total, desc=label, unit="task", file=sys.stderr, dynamic_ncols=True, mininterval=interval)


def _completed_rows(row_of, todo, workers, scheduler):
    """Yields row_of(key) for every key in todo, in the order they finish: local threads, or Dask."""
    if scheduler is None:
        with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            for fut in as_completed([pool.submit(row_of, k) for k in todo]):
                yield fut.result()
        return
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise RuntimeError("scheduler: Dask is not installed (pip install 'finger_lq[dask]')") from e
    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        # pure=False: equal keys of different studies must not be merged by Dask's cache.
        for fut in dask_completed(client.map(row_of, todo, pure=False)):
            yield fut.result()
    finally:
        if own:
            client.close()


def _run_rows(keys, row_of, out: Path, columns, key_column: str, workers, progress, label, scheduler=None):
    """Runs row_of(key) for every key not yet in `out` and appends each row as it finishes."""
    out.parent.mkdir(parents=True, exist_ok=True)
    _drop_partial_last_line(out)
    if out.exists() and out.stat().st_size > 0:
        # Resume only a table of this study: rows appended under another header would be misread.
        with out.open(newline="") as f:
            header = next(csv.reader(f), [])
        if header != list(columns):
            raise ValueError(f"out: {out} holds a table with other columns ({', '.join(header[:4])}, ...), not this "
                             f"study's ({', '.join(columns[:4])}, ...); choose another file or remove it")
    done = {round(r[key_column], 9) for r in _read_rows(out)}
    todo = [k for k in keys if round(float(k), 9) not in done]
    new_file = not out.exists() or out.stat().st_size == 0
    bar = _progress_bar(len(todo), label, progress)
    try:
        with out.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=columns)
            if new_file:
                w.writeheader()
                f.flush()
            for row in _completed_rows(row_of, todo, workers, scheduler):
                # Rows are written here, by this thread only: no lock needed.
                w.writerow({k: _cell(v) for k, v in row.items()})
                f.flush()
                os.fsync(f.fileno())
                if bar is not None:
                    bar.update()
    finally:
        if bar is not None:
            bar.close()


def switching_time_sweep(config: TaskConfig | None = None, leads_ms=range(0, 201, 10), out="switching_time.csv",
                         workers: int | None = None, progress=True, scheduler=None) -> dict:
    """Sweeps the switch from `leads_ms` before the planned contact (t_contact) and writes one row per lead to
    `out` (CSV). Leads already in `out` are not run again (resume). `scheduler`: a Dask scheduler address or
    Client to run the tasks on (default: local threads, `workers` of them). Returns read_sweep(out)."""
    config = config or TaskConfig.paper()
    out = Path(out)
    _run_rows([float(l) for l in leads_ms], functools.partial(switching_row, config), out, SWEEP_COLUMNS, "lead_ms",
              workers, progress, "switching-time sweep", scheduler)
    return read_sweep(out)


def plot_switching_time(sweep: dict, ax=None, paper_lead_ms: float = 150.0):
    """Impact impulse and final force against the switch lead [ms], with the human figures and the paper's
    150 ms marked; failed leads as red crosses."""
    from .plot import _axes

    ax = _axes(ax)
    lead = sweep["lead_ms"]
    ax.plot(lead, sweep["impact_impulse_Ns"] * 1e3, "o-", label="impact impulse [mN s]")
    ax.plot(lead, sweep["peak_lambda_N"] * 10, "s-", label="peak lambda [N] x 10")
    bad = sweep["success"] == 0
    if bad.any():
        ax.plot(lead[bad], sweep["impact_impulse_Ns"][bad] * 1e3, "rx", ms=10, label="task failed")
    for name, ms in HUMAN_MARKERS_MS.items():
        ax.axvline(ms, color="0.5", ls=":", lw=1, label=name)
    ax.axvline(paper_lead_ms, color="k", ls="--", lw=1, label="paper (150 ms)")
    ax.set_xlabel("switch before planned contact [ms]")
    ax.set_ylabel("impulse [mN s] / peak force [0.1 N]")
    ax.set_title("Switching-time sweep")
    ax.legend(loc="best", fontsize="x-small")
    return ax


# --------------------------------------------------------------------------- surface uncertainty
def uncertainty_columns(dof: int = 3) -> list:
    """The surface-uncertainty table's columns for a finger of `dof` joints (one start perturbation each)."""
    return (["sample", "surface_offset_m"] + [f"start_dtheta{i + 1}_deg" for i in range(dof)] +
            ["ok", "contact_time_s", "impact_impulse_Ns", "peak_lambda_N", "final_lambda_N", "final_posture_error_deg",
             "pulling_samples", "force_success", "posture_success", "success"])


UNCERTAINTY_COLUMNS = uncertainty_columns(3)  # the paper's finger
SUCCESS_CRITERIA = ("force", "full")


def uncertainty_row(config: TaskConfig, sample: int, seed: int, offset_range_m: float, start_sigma_deg: float,
                    lambda_tol: float = 0.01, posture_tol_deg: float = 0.1, criterion: str = "force",
                    with_approach: bool = False):
    """One Monte Carlo sample: the real surface shifted by U(-offset_range, offset_range) from the modelled one
    (the controllers are designed for the modelled surface; only the simulation sees the shift) and the start
    posture perturbed by N(0, start_sigma^2) per joint. Sample i draws from its own stream (seed, i), so the
    result does not depend on the order or the number of workers.

    force_success: the run is ok, lambda ends within `lambda_tol` of its reference and the finger never pulls;
    posture_success: the posture ends within `posture_tol_deg` of theta0. success is force_success for
    criterion "force" (the default: a surface that is not where it was modelled makes theta0 unreachable by
    construction, since the fingertip is held on the real surface) and both for "full". with_approach: also
    return the approach speed at touchdown under the key "_approach" (surface_uncertainty_strategies)."""
    if criterion not in SUCCESS_CRITERIA:
        raise ValueError(f"criterion: expected one of {', '.join(SUCCESS_CRITERIA)}, got {criterion!r}")
    rng = np.random.default_rng([seed, int(sample)])
    offset = float(rng.uniform(-offset_range_m, offset_range_m))
    dtheta = rng.normal(0.0, start_sigma_deg, config.dof)
    c = copy.copy(config)
    c.theta_start_deg = np.asarray(config.theta_start_deg) + dtheta
    c.surface_shift = offset
    nan = math.nan
    base = {"sample": float(sample), "surface_offset_m": offset,
            **{f"start_dtheta{i + 1}_deg": float(d) for i, d in enumerate(dtheta)}}
    try:
        r = run_task(c)
    except ValueError:  # the perturbed start is through the (real) surface: a failed sample, not a crash
        return {**base, "ok": 0, "contact_time_s": nan, "impact_impulse_Ns": nan, "peak_lambda_N": nan,
                "final_lambda_N": nan, "final_posture_error_deg": nan, "pulling_samples": 0, "force_success": 0,
                "posture_success": 0, "success": 0, **({"_approach": nan} if with_approach else {})}
    sim = r.summary["simulation"]
    num = lambda v: nan if v is None else float(v)  # noqa: E731
    fl = num(sim["final_lambda_N"])
    force_ok = _force_ok(r, c, lambda_tol)
    posture_ok = bool(num(sim["final_posture_error_deg"]) <= posture_tol_deg)
    success = force_ok if criterion == "force" else force_ok and posture_ok
    return {**base, "ok": int(r.ok), "contact_time_s": num(sim["contact_time_s"]),
            "impact_impulse_Ns": num(sim["impact_impulse_Ns"]), "peak_lambda_N": num(sim["peak_lambda_N"]),
            "final_lambda_N": fl, "final_posture_error_deg": num(sim["final_posture_error_deg"]),
            "pulling_samples": int(sim["pulling_samples"]), "force_success": int(force_ok),
            "posture_success": int(posture_ok), "success": int(success),
            **({"_approach": num(sim["approach_velocity_m_s"])} if with_approach else {})}


def _uncertainty_row_of(config, seed, offset_range_m, start_sigma_deg, criterion, sample):
    return uncertainty_row(config, int(sample), seed, offset_range_m, start_sigma_deg, criterion=criterion)


def surface_uncertainty(config: TaskConfig | None = None, samples: int = 200, seed: int = 1,
                        offset_range_m: float = 3e-3, start_sigma_deg: float = 2.0, out="surface_uncertainty.csv",
                        workers: int | None = None, progress=True, scheduler=None, criterion: str = "force") -> dict:
    """Monte Carlo over the real surface's position (uniform within +/- offset_range_m of the modelled one) and
    the start posture (normal, start_sigma_deg per joint): one CSV row per sample, resumable, deterministic
    for a seed. `criterion`: "force" (default) or "full" (force and posture), see uncertainty_row.
    `scheduler`: as for switching_time_sweep. Returns the table (read_sweep) with 'success_rate' added."""
    if criterion not in SUCCESS_CRITERIA:
        raise ValueError(f"criterion: expected one of {', '.join(SUCCESS_CRITERIA)}, got {criterion!r}")
    config = config or TaskConfig.paper()
    out = Path(out)
    _run_rows([float(i) for i in range(samples)],
              functools.partial(_uncertainty_row_of, config, seed, offset_range_m, start_sigma_deg, criterion), out,
              uncertainty_columns(config.dof), "sample", workers, progress, "surface-uncertainty Monte Carlo", scheduler)
    table = read_sweep(out, uncertainty_columns(config.dof), "sample")
    table["success_rate"] = float(np.mean(table["success"])) if len(table["success"]) else math.nan
    return table


def plot_surface_uncertainty(table: dict, fig=None):
    """Impact impulse and peak force against the surface offset (successes and failures marked)."""
    from .plot import _pyplot

    plt = _pyplot()
    fig = fig or plt.figure(figsize=(8, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    off = table["surface_offset_m"] * 1e3
    ok = table["success"] == 1
    for ax, key, scale, label in [(ax1, "impact_impulse_Ns", 1e3, "impact impulse [mN s]"),
                                  (ax2, "peak_lambda_N", 1.0, "peak lambda [N]")]:
        ax.plot(off[ok], table[key][ok] * scale, "o", ms=3, label="success")
        ax.plot(off[~ok], table[key][~ok] * scale, "rx", ms=5, label="failure")
        ax.set_xlabel("real surface - modelled [mm]")
        ax.set_ylabel(label)
        ax.legend(fontsize="x-small")
    fig.suptitle(f"Surface uncertainty: success rate {100 * table['success_rate']:.0f} %")
    return fig


# --------------------------------------------------------------------------- surface uncertainty: strategies
# The strategies of issue 15 run on the same samples (uncertainty_row's draws): what each changes in the task.
# Their settings are this study's choices (README "Surface uncertainty: strategies"). New strategies go at the end of
# STRATEGIES: a row's case is its strategy's index times the samples plus the sample, so the committed rows stay valid.
# The approach servo's normal speed: ~1.2 mN s of impulse on the paper's finger, and a surface 3 mm farther than
# modelled still touched by ~550 ms (0.02 m/s touches it at ~540 ms without the soft landing, ~640 ms with it).
APPROACH_SPEED_M_S = 0.03
# free_phase.landing_weight [s/m^2]: 1e-4 keeps the free phase's iLQR converging (109 iterations on the paper's task;
# 1e-3 took 132, 1e-2 and more reached the iteration limit) while, with sensing, it slows a touchdown 3 mm early
# from 0.067 to 0.018 m/s.
LANDING_WEIGHT = 1e-4
LANDING_BAND_M = 4e-3  # free_phase.landing_band: the study's +/- 3 mm and a margin
# The free phase re-planned from the measured state (free_phase.replan_every, replan_iterations): every 10 control
# periods, one iteration each, the shipped default (real-time iteration; BENCHMARKS.md "Free-phase re-planning").
MPC_REPLAN_EVERY = 10
MPC_REPLAN_ITERATIONS = 1
STRATEGIES = ("fixed_switch", "sensing", "sensing_approach", "soft_landing", "mpc", "combined",
              "mpc_sensing_approach")
STRATEGY_LABELS = {
    "fixed_switch": "the paper's fixed switch (t_switch)", "sensing": "contact sensing (touchdown_or_time)",
    "sensing_approach": "sensing + approach servo", "soft_landing": "soft landing (free phase)",
    "mpc": "MPC re-planning (fixed switch)", "combined": "sensing + approach servo + soft landing",
    "mpc_sensing_approach": "MPC + sensing + approach servo",
}
BUILT_STRATEGIES = STRATEGIES


def strategy_config(config: TaskConfig, strategy: str) -> TaskConfig:
    """`config` with `strategy` (one of BUILT_STRATEGIES) applied."""
    from ._core import ContactSwitch

    if strategy not in BUILT_STRATEGIES:
        raise ValueError(f"strategy: expected one of {', '.join(BUILT_STRATEGIES)}, got {strategy!r}")
    c = copy.copy(config)
    if strategy in ("sensing", "sensing_approach", "combined", "mpc_sensing_approach"):
        c.contact_switch = ContactSwitch.touchdown_or_time
    if strategy in ("sensing_approach", "combined", "mpc_sensing_approach"):
        c.approach_speed = APPROACH_SPEED_M_S
    if strategy in ("mpc", "mpc_sensing_approach"):
        c.replan_every = MPC_REPLAN_EVERY
        c.replan_iterations = MPC_REPLAN_ITERATIONS
    if strategy in ("soft_landing", "combined"):
        c.landing_weight = LANDING_WEIGHT
        c.landing_band = LANDING_BAND_M
    return c


def strategy_columns(dof: int = 3) -> list:
    """The strategies table's columns: case (strategy index x samples + sample), strategy (index into STRATEGIES),
    then uncertainty_columns(dof) and the approach speed at touchdown."""
    return ["case", "strategy"] + uncertainty_columns(dof) + ["approach_velocity_m_s"]


def _strategy_row_of(config, samples, seed, offset_range_m, start_sigma_deg, case):
    case = int(case)
    index, sample = divmod(case, samples)
    strategy = STRATEGIES[index]
    row = uncertainty_row(strategy_config(config, strategy), sample, seed, offset_range_m, start_sigma_deg,
                          with_approach=True)
    approach = row.pop("_approach")
    return {"case": float(case), "strategy": float(index), **row, "approach_velocity_m_s": approach}


def surface_uncertainty_strategies(config: TaskConfig | None = None, samples: int = 200, seed: int = 1,
                                   offset_range_m: float = 3e-3, start_sigma_deg: float = 2.0,
                                   out="surface_uncertainty_strategies.csv", workers: int | None = None, progress=True,
                                   scheduler=None, strategies=BUILT_STRATEGIES) -> dict:
    """surface_uncertainty's samples (the same draws for a seed) under each of `strategies`: one CSV row per
    (strategy, sample), resumable. Returns read_sweep(out, strategy_columns, "case")."""
    config = config or TaskConfig.paper()
    for s in strategies:
        if s not in BUILT_STRATEGIES:
            raise ValueError(f"strategies: expected some of {', '.join(BUILT_STRATEGIES)}, got {s!r}")
    out = Path(out)
    cases = [float(STRATEGIES.index(s) * samples + i) for s in strategies for i in range(samples)]
    _run_rows(cases, functools.partial(_strategy_row_of, config, samples, seed, offset_range_m, start_sigma_deg), out,
              strategy_columns(config.dof), "case", workers, progress, "surface-uncertainty strategies", scheduler)
    return read_sweep(out, strategy_columns(config.dof), "case")


STRATEGY_SUMMARY_COLUMNS = [
    "strategy", "label", "built", "samples", "force_success_pct", "nearer_samples", "nearer_touchdown_median_ms",
    "nearer_peak_lambda_median_N", "nearer_pulling_samples", "within_samples", "within_impulse_median_mNs",
    "farther_samples", "farther_impulse_median_mNs", "farther_approach_median_m_s", "meets_must_show",
]


def summarise_strategies(table: dict) -> list:
    """One dict per strategy (STRATEGY_SUMMARY_COLUMNS): issue 15's must-show figures. Nearer / farther: the real
    surface 1-3 mm nearer (offset in [-3, -1) mm) / farther ((1, 3] mm) than modelled; within: abs(offset) <= 1 mm.
    meets_must_show: >= 99 % force successes, nearer peak median <= 0.15 N with no pulling sample, farther impulse
    median <= 2.6 mN s."""
    rows = []
    med = lambda v: float(np.median(v)) if len(v) else math.nan  # noqa: E731
    for index, name in enumerate(STRATEGIES):
        sel = table["strategy"] == index if len(table["strategy"]) else np.array([], bool)
        row = {"strategy": name, "label": STRATEGY_LABELS[name], "built": int(name in BUILT_STRATEGIES)}
        if not sel.any():
            rows.append({**row, **{k: "" for k in STRATEGY_SUMMARY_COLUMNS if k not in row},
                         "samples": 0, "meets_must_show": "not run"})
            continue
        off = table["surface_offset_m"][sel]
        near, far, within = off < -1e-3, off > 1e-3, np.abs(off) <= 1e-3
        pick = lambda key, m: table[key][sel][m]  # noqa: E731
        success = float(np.mean(table["force_success"][sel])) * 100
        near_peak, near_pull = med(pick("peak_lambda_N", near)), int(np.sum(pick("pulling_samples", near) > 0))
        far_impulse = med(pick("impact_impulse_Ns", far)) * 1e3
        rows.append({
            **row, "samples": int(sel.sum()), "force_success_pct": success, "nearer_samples": int(near.sum()),
            "nearer_touchdown_median_ms": med(pick("contact_time_s", near)) * 1e3,
            "nearer_peak_lambda_median_N": near_peak, "nearer_pulling_samples": near_pull,
            "within_samples": int(within.sum()), "within_impulse_median_mNs": med(pick("impact_impulse_Ns", within)) * 1e3,
            "farther_samples": int(far.sum()), "farther_impulse_median_mNs": far_impulse,
            "farther_approach_median_m_s": med(pick("approach_velocity_m_s", far)),
            "meets_must_show": "yes" if success >= 99 and near_peak <= 0.15 and near_pull == 0 and far_impulse <= 2.6
            else "no",
        })
    return rows


def write_strategy_summary(rows: list, path) -> Path:
    """Writes summarise_strategies' rows as a CSV (numbers to 4 significant digits)."""
    path = Path(path)
    fmt = lambda v: ("" if math.isnan(v) else f"{v:.4g}") if isinstance(v, float) else v  # noqa: E731
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=STRATEGY_SUMMARY_COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(r.get(k, "")) for k in STRATEGY_SUMMARY_COLUMNS})
    return path


def plot_strategies(table: dict, fig=None):
    """Peak force and impact impulse against the surface offset, one colour per strategy; failures crossed."""
    from .plot import _pyplot

    plt = _pyplot()
    fig = fig or plt.figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    for index, name in enumerate(STRATEGIES):
        sel = table["strategy"] == index
        if not sel.any():
            continue
        off = table["surface_offset_m"][sel] * 1e3
        ok = table["force_success"][sel] == 1
        for ax, key, scale in ((ax1, "peak_lambda_N", 1.0), (ax2, "impact_impulse_Ns", 1e3)):
            y = table[key][sel] * scale
            ax.plot(off[ok], y[ok], "o", ms=2.5, color=f"C{index}", label=STRATEGY_LABELS[name])
            ax.plot(off[~ok], y[~ok], "x", ms=5, color=f"C{index}")
    ax1.axhline(0.15, color="k", ls="--", lw=0.8, label="0.15 N")
    ax2.axhline(2.6, color="k", ls="--", lw=0.8, label="2.6 mN s")
    ax1.set_yscale("log")
    ax1.set_ylabel("peak lambda [N]")
    ax2.set_ylabel("impact impulse [mN s]")
    for ax in (ax1, ax2):
        ax.set_xlabel("real surface - modelled [mm]")
        for x in (-1, 1):
            ax.axvline(x, color="0.6", ls=":", lw=0.8)
    ax1.legend(fontsize="xx-small", loc="upper right")
    fig.suptitle("Surface uncertainty by strategy (o force held, no pulling; x not)")
    return fig


# --------------------------------------------------------------------------- force direction (friction)
FORCE_DIRECTION_COLUMNS = [
    "case", "mu", "angle_deg", "inside_cone", "ok", "touchdown_mode", "direction_error_deg", "magnitude_error_N",
    "final_lambda_n_N", "final_lambda_t_N", "max_cone_ratio", "slip_events", "stick_events", "liftoff_events",
    "final_posture_error_deg", "success",
]
FORCE_DIRECTION_MUS = (0.3, 0.5, 1.0)
FORCE_DIRECTION_ANGLES_DEG = tuple(range(-60, 61, 10))


def force_direction_row(config: TaskConfig, mus, angles_deg, case: int, direction_tol_deg: float = 1.0,
                        magnitude_tol: float = 1e-3):
    """Runs the task with surface.friction = mus[case // len(angles)] and the force at angles[case % len(angles)]
    from the normal, and returns its row (FORCE_DIRECTION_COLUMNS). success (the direction is achieved): in contact
    and sticking at the end, the direction within `direction_tol_deg` and the magnitude within `magnitude_tol` of
    the reference, and no slip once stuck (a touchdown that slides and then sticks counts: touchdown_mode 2)."""
    case = int(case)
    mu = float(mus[case // len(angles_deg)])
    angle = float(angles_deg[case % len(angles_deg)])
    c = copy.copy(config)
    c.friction = mu
    c.force_angle_deg = angle
    r = run_task(c)
    f = r.summary["friction"]
    num = lambda v: math.nan if v is None else float(v)  # noqa: E731
    mode = r.column("contact_mode")
    touching = np.flatnonzero(mode > 0)
    touchdown = 0 if touching.size == 0 else int(mode[touching[0]])
    slips_once_stuck = int(f["slip_events"]) - (1 if touchdown == 2 else 0)
    final_n, final_t = (num(v) for v in f["final_force_N"])
    dir_err, mag_err = num(f["direction_error_deg"]), num(f["magnitude_error_N"])
    success = (mode[-1] == 1 and dir_err <= direction_tol_deg and mag_err <= magnitude_tol and slips_once_stuck == 0
               and int(f["liftoff_events"]) == 0)
    return {
        "case": float(case), "mu": mu, "angle_deg": angle,
        "inside_cone": int(abs(math.radians(angle)) <= math.atan(mu)), "ok": int(r.ok), "touchdown_mode": touchdown,
        "direction_error_deg": dir_err, "magnitude_error_N": mag_err, "final_lambda_n_N": final_n,
        "final_lambda_t_N": final_t, "max_cone_ratio": num(f["max_cone_ratio"]), "slip_events": int(f["slip_events"]),
        "stick_events": int(f["stick_events"]), "liftoff_events": int(f["liftoff_events"]),
        "final_posture_error_deg": num(r.summary["simulation"]["final_posture_error_deg"]), "success": int(success),
    }


def force_direction_study(config: TaskConfig | None = None, mus=FORCE_DIRECTION_MUS,
                          angles_deg=FORCE_DIRECTION_ANGLES_DEG, out="force_direction.csv", workers: int | None = None,
                          progress=True, scheduler=None) -> dict:
    """At the task's posture, the force directed `angles_deg` off the normal for each friction coefficient in `mus`:
    one row per (mu, angle) in `out` (CSV, resumable), keyed by `case` = i_mu * len(angles) + i_angle.
    Returns read_sweep(out, FORCE_DIRECTION_COLUMNS, "case")."""
    config = config or TaskConfig.paper()
    out = Path(out)
    cases = [float(i) for i in range(len(mus) * len(angles_deg))]
    row_of = functools.partial(force_direction_row, config, tuple(mus), tuple(angles_deg))
    _run_rows(cases, row_of, out, FORCE_DIRECTION_COLUMNS, "case", workers, progress, "force-direction study",
              scheduler)
    return read_sweep(out, FORCE_DIRECTION_COLUMNS, "case")


def plot_force_direction(table: dict, fig=None):
    """The final direction error and posture error against the reference direction, one line per mu; the
    directions achieved as filled markers, the others as crosses; the cone's edges +/- atan(mu) dotted."""
    from .plot import _pyplot

    plt = _pyplot()
    fig = fig or plt.figure(figsize=(9, 3.8))
    ax1, ax2 = fig.subplots(1, 2)
    for j, mu in enumerate(sorted(set(table["mu"].tolist()))):
        sel = table["mu"] == mu
        a, ok = table["angle_deg"][sel], table["success"][sel] == 1
        colour = f"C{j}"
        for ax, key in ((ax1, "direction_error_deg"), (ax2, "final_posture_error_deg")):
            y = table[key][sel]
            ax.plot(a, y, "-", color=colour, lw=1, label=f"mu = {mu:g}")
            ax.plot(a[ok], y[ok], "o", color=colour, ms=4)
            ax.plot(a[~ok], y[~ok], "x", color=colour, ms=6)
            edge = math.degrees(math.atan(mu))
            ax.axvline(edge, color=colour, ls=":", lw=0.8)
            ax.axvline(-edge, color=colour, ls=":", lw=0.8)
    ax1.axhline(1.0, color="k", ls="--", lw=0.8, label="1 deg")
    ax1.set_yscale("log")
    ax1.set_ylabel("final direction error [deg]")
    ax2.set_yscale("log")
    ax2.set_ylabel("final posture error [deg]")
    for ax in (ax1, ax2):
        ax.set_xlabel("reference direction from the normal [deg]")
        ax.legend(fontsize="x-small")
    fig.suptitle("Force direction: o achieved (1 deg, 1 mN, no slip once stuck), x not")
    return fig


# --------------------------------------------------------------------------- neuromuscular switching time
# Issue 18, item 6: the switching-time sweep across the actuator's lag (actuator.time_constant) and command
# delay (actuator.delay).
NEUROMUSCULAR_TIME_CONSTANTS_MS = (0, 10, 20, 40, 60)
NEUROMUSCULAR_DELAYS_MS = (0, 20)
NEUROMUSCULAR_LEADS_MS = tuple(range(0, 201, 10))
NEUROMUSCULAR_COLUMNS = ["case", "time_constant_ms", "delay_ms"] + SWEEP_COLUMNS + ["force_overshoot_N"]
NEUROMUSCULAR_SUMMARY_COLUMNS = [
    "time_constant_ms", "delay_ms", "leads", "successes", "lead_min_impulse_ms", "min_impact_impulse_Ns",
    "success_at_min_impulse", "lead_min_overshoot_ms", "min_force_overshoot_N", "success_at_min_overshoot",
]


def neuromuscular_row(config: TaskConfig, time_constants_ms, delays_ms, leads_ms, case: int):
    """The switching-time row (switching_row) of the task with actuator.time_constant = time_constants_ms[i],
    actuator.delay = delays_ms[j] and the switch leads_ms[l] before the planned contact, for
    case = (i * len(delays_ms) + j) * len(leads_ms) + l; adds force_overshoot_N = peak lambda - the force target."""
    case = int(case)
    nl, nd = len(leads_ms), len(delays_ms)
    i, rest = divmod(case, nd * nl)
    j, l = divmod(rest, nl)
    c = copy.copy(config)
    c.actuator_time_constant = float(time_constants_ms[i]) * 1e-3
    c.actuator_delay = float(delays_ms[j]) * 1e-3
    row = switching_row(c, float(leads_ms[l]))
    target = c.lambda_ref if c.lambda_ref is not None else c.lambda0
    return {"case": float(case), "time_constant_ms": float(time_constants_ms[i]), "delay_ms": float(delays_ms[j]),
            **row, "force_overshoot_N": row["peak_lambda_N"] - target}


def neuromuscular_study(config: TaskConfig | None = None, time_constants_ms=NEUROMUSCULAR_TIME_CONSTANTS_MS,
                        delays_ms=NEUROMUSCULAR_DELAYS_MS, leads_ms=NEUROMUSCULAR_LEADS_MS,
                        out="neuromuscular_switching.csv", workers: int | None = None, progress=True,
                        scheduler=None) -> dict:
    """The switching-time sweep (leads_ms before the planned contact) for every (lag T, delay) setting: one row
    per (T, delay, lead) in `out` (CSV, resumable), keyed by `case` (neuromuscular_row). Returns
    read_sweep(out, NEUROMUSCULAR_COLUMNS, "case")."""
    config = config or TaskConfig.paper()
    out = Path(out)
    cases = [float(i) for i in range(len(time_constants_ms) * len(delays_ms) * len(leads_ms))]
    row_of = functools.partial(neuromuscular_row, config, tuple(time_constants_ms), tuple(delays_ms),
                               tuple(leads_ms))
    _run_rows(cases, row_of, out, NEUROMUSCULAR_COLUMNS, "case", workers, progress, "neuromuscular study", scheduler)
    return read_sweep(out, NEUROMUSCULAR_COLUMNS, "case")


def _settings(table: dict):
    """The (T, delay) settings of a neuromuscular table, in order, with each one's row mask (sorted by lead)."""
    pairs = sorted(set(zip(table["time_constant_ms"].tolist(), table["delay_ms"].tolist())), key=lambda p: (p[1], p[0]))
    return [(T, d, (table["time_constant_ms"] == T) & (table["delay_ms"] == d)) for T, d in pairs]


def summarise_neuromuscular(table: dict) -> list:
    """Per (T, delay) setting: how many leads succeed, the lead that minimises the impact impulse and the one that
    minimises the force overshoot (over the leads with a touchdown; ties: the shortest lead), and whether the task
    succeeds there. A list of dicts (NEUROMUSCULAR_SUMMARY_COLUMNS)."""
    rows = []
    for T, d, sel in _settings(table):
        lead = table["lead_ms"][sel]
        out = {"time_constant_ms": T, "delay_ms": d, "leads": int(sel.sum()), "successes": int(table["success"][sel].sum())}
        for key, name, best in (("impact_impulse_Ns", "impulse", "min_impact_impulse_Ns"),
                                ("force_overshoot_N", "overshoot", "min_force_overshoot_N")):
            y = table[key][sel]
            finite = np.flatnonzero(np.isfinite(y))
            k = int(finite[np.argmin(y[finite])]) if finite.size else None  # argmin: the first (shortest) of ties
            out[f"lead_min_{name}_ms"] = math.nan if k is None else float(lead[k])
            out[best] = math.nan if k is None else float(y[k])
            out[f"success_at_min_{name}"] = 0 if k is None else int(table["success"][sel][k])
        rows.append(out)
    return rows


def write_neuromuscular_summary(rows: list, path) -> Path:
    """The summary rows as a CSV (NEUROMUSCULAR_SUMMARY_COLUMNS), written whole."""
    path = Path(path)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=NEUROMUSCULAR_SUMMARY_COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: _cell(v) for k, v in r.items()})
    return path


def plot_neuromuscular(table: dict, fig=None, paper_lead_ms: float = 150.0):
    """Impact impulse and force overshoot against the switch lead, one curve per (T, delay) setting (colour: T;
    solid: no delay, dashed: the delay), failed leads as crosses, the human figures and the paper's 150 ms marked."""
    from .plot import _pyplot

    plt = _pyplot()
    fig = fig or plt.figure(figsize=(11, 4.5))
    ax1, ax2 = fig.subplots(1, 2)
    Ts = sorted(set(table["time_constant_ms"].tolist()))
    for T, d, sel in _settings(table):
        colour = f"C{Ts.index(T)}"
        ls = "-" if d == 0 else "--"
        lead, ok = table["lead_ms"][sel], table["success"][sel] == 1
        for ax, key, scale in ((ax1, "impact_impulse_Ns", 1e3), (ax2, "force_overshoot_N", 1e3)):
            y = table[key][sel] * scale
            ax.plot(lead, y, ls, color=colour, lw=1.2, marker="o" if d == 0 else "s", ms=3,
                    label=f"T = {T:g} ms, delay {d:g} ms")
            if (~ok).any():
                ax.plot(lead[~ok], y[~ok], "x", color=colour, ms=7)
    for ax in (ax1, ax2):
        for name, ms in HUMAN_MARKERS_MS.items():
            ax.axvline(ms, color="0.5", ls=":", lw=1)
            ax.text(ms, 1.0, f" {name}", rotation=90, va="top", ha="right", fontsize="xx-small", color="0.4",
                    transform=ax.get_xaxis_transform())
        ax.axvline(paper_lead_ms, color="k", ls="--", lw=0.8)
        ax.set_xlabel("switch before planned contact [ms]")
    ax1.set_ylabel("impact impulse [mN s]")
    # Symmetric log: the settings whose loop diverges (lag and delay together) reach 1e8 mN; the others stay below 50.
    ax2.set_yscale("symlog", linthresh=1.0)
    ax2.set_ylim(bottom=-1.0)
    ax2.set_ylabel("force overshoot: peak lambda - lambda_ref [mN] (symlog)")
    ax2.legend(fontsize="xx-small", ncol=2, loc="best")
    fig.suptitle("Switching time across the neuromuscular lag T and delay (x: task failed; dashed black: paper 150 ms)")
    return fig


# --------------------------------------------------------------------------- command line
def main(argv=None) -> int:
    """finger_lq-study: run a study of a task file and write its CSV and plot."""
    import argparse

    from ._core import load_task
    from .plot import _pyplot, save_atomic

    ap = argparse.ArgumentParser(prog="finger_lq-study", description=main.__doc__)
    sub = ap.add_subparsers(dest="study", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", help="task file (default: the paper's task, apps/paper.yaml)")
    common.add_argument("--out", default="out", help="output folder (default: out)")
    common.add_argument("--workers", type=int, help="local threads (default: one per core)")
    common.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port) to run the tasks on")
    common.add_argument("--quiet", action="store_true", help="no progress bar")
    sw = sub.add_parser("switching-time", parents=[common], help="sweep the switch lead before contact")
    sw.add_argument("--leads-ms", type=float, nargs=3, metavar=("FROM", "TO", "STEP"), default=(0, 200, 10))
    su = sub.add_parser("surface-uncertainty", parents=[common], help="Monte Carlo over the surface and start")
    su.add_argument("--samples", type=int, default=200)
    su.add_argument("--seed", type=int, default=1)
    su.add_argument("--offset-mm", type=float, default=3.0, help="surface offset range +/- [mm]")
    su.add_argument("--start-sigma-deg", type=float, default=2.0)
    su.add_argument("--criterion", choices=SUCCESS_CRITERIA, default="force")
    st = sub.add_parser("surface-strategies", parents=[common],
                        help="the surface-uncertainty samples under each strategy (issue 15): table and figure")
    st.add_argument("--samples", type=int, default=200)
    st.add_argument("--seed", type=int, default=1)
    st.add_argument("--offset-mm", type=float, default=3.0, help="surface offset range +/- [mm]")
    st.add_argument("--start-sigma-deg", type=float, default=2.0)
    sub.add_parser("neuromuscular", parents=[common],
                   help="the switching-time sweep for lags T in 0, 10, 20, 40, 60 ms and delays 0, 20 ms (issue 18)")
    sub.add_parser("force-direction", parents=[common],
                   help="the force directed -60..60 deg off the normal for mu in 0.3, 0.5, 1.0 (friction)")
    a = ap.parse_args(argv)
    try:
        config = load_task(a.config) if a.config else TaskConfig.paper()
        out = Path(a.out)
        if a.study == "switching-time":
            lo, hi, step = a.leads_ms
            if step <= 0 or hi < lo:
                raise ValueError("--leads-ms: expected FROM <= TO and STEP > 0")
            leads = [lo + i * step for i in range(int(math.floor((hi - lo) / step + 1e-9)) + 1)]
            csv_path = out / "switching_time.csv"
            table = switching_time_sweep(config, leads, csv_path, a.workers, not a.quiet, a.scheduler)
            ax = plot_switching_time(table)
            fig = ax.figure
            summary = f"{len(table['lead_ms'])} leads, {int(table['success'].sum())} succeed"
        elif a.study == "surface-strategies":
            if a.samples < 1:
                raise ValueError(f"--samples: expected >= 1, got {a.samples}")
            csv_path = out / "surface_uncertainty_strategies.csv"
            table = surface_uncertainty_strategies(config, a.samples, a.seed, a.offset_mm * 1e-3, a.start_sigma_deg,
                                                   csv_path, a.workers, not a.quiet, a.scheduler)
            rows = summarise_strategies(table)
            write_strategy_summary(rows, out / "surface_uncertainty_strategies_summary.csv")
            fig = plot_strategies(table)
            summary = "; ".join(f"{r['strategy']}: {r['meets_must_show']}" for r in rows)
        elif a.study == "neuromuscular":
            csv_path = out / "neuromuscular_switching.csv"
            table = neuromuscular_study(config, out=csv_path, workers=a.workers, progress=not a.quiet,
                                        scheduler=a.scheduler)
            rows = summarise_neuromuscular(table)
            write_neuromuscular_summary(rows, out / "neuromuscular_switching_summary.csv")
            fig = plot_neuromuscular(table)
            summary = "; ".join(f"T {r['time_constant_ms']:g} ms, delay {r['delay_ms']:g} ms: {r['successes']}/"
                                f"{r['leads']} succeed" for r in rows)
        elif a.study == "force-direction":
            csv_path = out / "force_direction.csv"
            table = force_direction_study(config, out=csv_path, workers=a.workers, progress=not a.quiet,
                                          scheduler=a.scheduler)
            fig = plot_force_direction(table)
            summary = f"{len(table['case'])} cases, {int(table['success'].sum())} directions achieved"
        else:
            if a.samples < 1:
                raise ValueError(f"--samples: expected >= 1, got {a.samples}")
            csv_path = out / "surface_uncertainty.csv"
            table = surface_uncertainty(config, a.samples, a.seed, a.offset_mm * 1e-3, a.start_sigma_deg, csv_path,
                                        a.workers, not a.quiet, a.scheduler, a.criterion)
            fig = plot_surface_uncertainty(table)
            summary = f"{len(table['sample'])} samples, success rate {100 * table['success_rate']:.1f} % ({a.criterion})"
        fig.tight_layout()
        png = save_atomic(fig, csv_path.with_suffix(".png"))
        _pyplot().close(fig)
    except (ValueError, TypeError, RuntimeError, OSError) as e:
        print(f"finger_lq-study: {e}", file=sys.stderr)
        return 2 if isinstance(e, (ValueError, TypeError)) else 1
    if not a.quiet:
        print(f"{summary}; wrote {csv_path} and {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
