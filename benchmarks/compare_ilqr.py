#!/usr/bin/env python3
"""Compare finger_lq's iLQR with Crocoddyl's DDP and a plain NumPy iLQR on the paper's free phase.

Benchmark-only dependencies: `crocoddyl` and `pin` (PyPI). Figures, not assertions.

Like for like (issue 16; BENCHMARKS.md's table): after `benchmarks/peer/build.sh`,

    python benchmarks/compare_ilqr.py --peer build/peer [--rounds 7] [--reps 3] [--n6] [--n12]

`--instructions` adds the instructions each solver executes per solve and per backward pass (valgrind's
callgrind on the generic build, capped within 1e-9 of J*): a machine-independent ratio beside the wall-time
ones, which follow each program's instructions per cycle on the machine at hand. `--rounds 0` prints only it.

runs Crocoddyl's SolverDDP in C++ on the SAME discrete problem as finger_lq (explicit Euler,
benchmarks/peer/croc_explicit_euler.cpp), tuned as its users tune it for this problem, interleaved
with finger_lq's generic (-O3) and -march=native builds of bench_ilqr; see `peer_compare`.

The older Python-level comparison (below, `--bench`) runs Crocoddyl on ITS semi-implicit scheme with
its default regularisation; it is kept for the NumPy row:

    python benchmarks/compare_ilqr.py --bench build/ilqr/benchmarks/bench_ilqr [--n 3] [--N 500]

* Crocoddyl's `IntegratedActionModelEuler` is semi-implicit (v' = v + dt a, q' = q + dt v'), so
  Crocoddyl is compared with finger_lq on that scheme (`bench_ilqr --semi-implicit`, which runs
  `SemiImplicitEulerChainModel`). Crocoddyl's absolute stopping threshold (th_stop, on the squared
  gradient) is set to 0 and its time "to the optimum" is that of the smallest iteration count
  whose cost is within 1e-9 relative of finger_lq's optimum.
* The NumPy iLQR is the same Gauss-Newton iLQR (feedback rollout, backtracking line search) written
  with NumPy per node; it calls `finger_lq.free_dynamics` for F, F_x, F_u (the bound C++ model),
  on the paper's explicit Euler, and is compared with finger_lq's explicit-Euler solve.
"""
import argparse
import math
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

DEG = math.pi / 180.0
# bench_ilqr.cpp's kWellPosedVelocityWeight: the uniform chains' running velocity weight (--n12)
W_CHAIN = 1e-8


def paper_problem(n):
    if n == 3:
        x0 = np.array([78.41, 28.04, 28.09]) * DEG
        target = np.array([60.0, 30.0, 36.8699]) * DEG
        lengths, masses = np.array([0.06, 0.06, 0.05]), np.array([0.05, 0.05, 0.03])
    else:  # as bench_ilqr.cpp's uniform chains
        x0 = np.array([78.41 if i == 0 else 28.0 * 3 / n for i in range(n)]) * DEG
        target = np.array([60.0 if i == 0 else 33.0 * 3 / n for i in range(n)]) * DEG
        lengths, masses = np.full(n, 0.17 / n), np.full(n, 0.13 / n)
    return (np.concatenate([x0, np.zeros(n)]), np.concatenate([target, np.zeros(n)]), lengths, masses)


# --------------------------------------------------------------------------- finger_lq (C++)
def run_bench(bench, scheme, n, N):
    # 15 solves (bench_ilqr's default) and velocity weight 0: the terminal-only problem of paper_problem(n), which
    # this older comparison's Crocoddyl and NumPy solvers use (bench_ilqr's n = 12 default carries a weight).
    out = subprocess.run([bench, scheme, str(n), str(N), "15", "0"], check=True, capture_output=True,
                         text=True).stdout
    fields = dict(kv.split("=") for kv in out.split())
    return {k: float(v) for k, v in fields.items()}


# --------------------------------------------------------------------------- Crocoddyl
def pinocchio_chain(lengths, masses):
    import pinocchio as pin

    model = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for i, (l, m) in enumerate(zip(lengths, masses)):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i}")
        # a point mass at the distal end of the link: com (l, 0, 0), no rotational inertia
        inertia = pin.Inertia(m, np.array([l, 0.0, 0.0]), np.zeros((3, 3)))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent, placement = jid, pin.SE3(np.eye(3), np.array([l, 0.0, 0.0]))
    model.gravity.setZero()
    return model


def check_pinocchio_matches(model, lengths, masses):
    """M and C of the Pinocchio chain against finger_lq's (the same model, or the comparison is void)."""
    import pinocchio as pin

    import finger_lq as fl

    chain = fl.Chain(fl.ChainParams.point_masses(lengths, masses))
    rng = np.random.default_rng(1)
    q, v = rng.uniform(-1, 1, len(lengths)), rng.uniform(-1, 1, len(lengths))
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    c = pin.nonLinearEffects(model, data, q, v)
    return (np.abs(M - chain.mass_matrix(q)).max() / np.abs(M).max(),
            np.abs(c - chain.coriolis(q, v)).max() / np.abs(c).max())


def crocoddyl_problem(x0, target, lengths, masses, N, dt, r, threads=1):
    import crocoddyl

    model = pinocchio_chain(lengths, masses)
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    nu = actuation.nu
    running = crocoddyl.CostModelSum(state, nu)
    running.addCost("effort", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, nu)), r)
    terminal = crocoddyl.CostModelSum(state, nu)
    terminal.addCost("target", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state, target, nu)), 1.0)
    run_iam = crocoddyl.IntegratedActionModelEuler(
        crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, running), dt)
    term_iam = crocoddyl.IntegratedActionModelEuler(
        crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, terminal), 0.0)
    problem = crocoddyl.ShootingProblem(x0, [run_iam] * N, term_iam)
    # finger_lq's solver is single-threaded, so one thread is the like-for-like default
    # (--croc-threads); Crocoddyl's OpenMP over the nodes' calc/calcDiff was 2x slower than one
    # thread in one run on this 2-core machine and 1.25x faster in another (BENCHMARKS.md).
    problem.nthreads = threads
    return problem, model


def crocoddyl_solve(problem, x0, N, nu, maxiter):
    import crocoddyl

    solver = crocoddyl.SolverDDP(problem)
    solver.th_stop = 1e-300  # must be > 0; this never stops it early (the optimum is ~1e-9)
    xs = [x0.copy() for _ in range(N + 1)]
    us = [np.zeros(nu) for _ in range(N)]
    t0 = time.perf_counter()
    solver.solve(xs, us, maxiter, False, 1e-9)
    return time.perf_counter() - t0, solver.cost, solver.iter


# --------------------------------------------------------------------------- NumPy iLQR
def numpy_ilqr(x0, target, n, N, dt, r, max_iter=200, rel_tol=1e-15):
    import finger_lq as fl

    chain = fl.Chain(fl.ChainParams.paper() if n == 3 else fl.ChainParams.uniform(n))
    nx, nu = 2 * n, n

    def rollout(xs, us, ks, Ks, alpha):
        x = x0.copy()
        xn, un, J = [x], [], 0.0
        for k in range(N):
            u = us[k] + alpha * ks[k] - Ks[k] @ (x - xs[k]) if ks is not None else us[k]
            J += 0.5 * dt * r * float(u @ u)
            x = x + dt * fl.free_dynamics(chain, x, u)[0]
            xn.append(x)
            un.append(u)
        return xn, un, J + 0.5 * float((x - target) @ (x - target))

    us = [np.zeros(nu) for _ in range(N)]
    xs, us, J = rollout(None, us, None, None, 0.0)
    t0 = time.perf_counter()
    iters = 0
    for it in range(max_iter):
        A, B = [], []
        for k in range(N):
            _, Fx, Fu = fl.free_dynamics(chain, xs[k], us[k], True)
            A.append(np.eye(nx) + dt * Fx)
            B.append(dt * Fu)
        Vx, Vxx = xs[N] - target, np.eye(nx)
        ks, Ks, dV1, dV2 = [None] * N, [None] * N, 0.0, 0.0
        Rd = dt * r * np.eye(nu)
        for k in range(N - 1, -1, -1):
            Qx, Qu = A[k].T @ Vx, Rd @ us[k] + B[k].T @ Vx
            Qxx, Qux, Quu = A[k].T @ Vxx @ A[k], B[k].T @ Vxx @ A[k], Rd + B[k].T @ Vxx @ B[k]
            L = np.linalg.cholesky(Quu)
            kk = -np.linalg.solve(L.T, np.linalg.solve(L, Qu))
            KK = np.linalg.solve(L.T, np.linalg.solve(L, Qux))
            ks[k], Ks[k] = kk, KK
            dV1 += kk @ Qu
            dV2 += 0.5 * kk @ Quu @ kk
            Vx = Qx - KK.T @ Quu @ kk - KK.T @ Qu + Qux.T @ kk
            Vxx = Qxx + KK.T @ Quu @ KK - KK.T @ Qux - Qux.T @ KK
            Vxx = 0.5 * (Vxx + Vxx.T)
        if -(dV1 + dV2) <= rel_tol * J:
            break
        alpha = 1.0
        for _ in range(30):
            xn, un, Jn = rollout(xs, us, ks, Ks, alpha)
            if J - Jn >= 1e-4 * -(alpha * dV1 + alpha ** 2 * dV2) and Jn <= J:
                break
            alpha *= 0.5
        else:
            break
        xs, us, J = xn, un, Jn
        iters += 1
    return time.perf_counter() - t0, J, iters


# --------------------------------------------------------------------------- like for like (C++ peer)
def _run_kv(cmd):
    """One key=value line from a peer program; lists (comma-separated) become lists of floats."""
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    fields = dict(kv.split("=", 1) for kv in out.split())
    return {k: [float(x) for x in v.split(",")] if "," in v or k in ("times_ms", "cpu_ms", "history") else float(v)
            for k, v in fields.items()}


def _check_lines(cmd):
    rows = []
    for line in subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.splitlines():
        f = dict(kv.split("=", 1) for kv in line.split())
        rows.append((np.array([float(x) for x in f["M"].split(",")]), np.array([float(x) for x in f["F"].split(",")])))
    return rows


def _first_within(history, J_star, rel=1e-9):
    """The first iteration whose cost is within `rel` of J* (history[0] is the initial rollout)."""
    return next((k for k, c in enumerate(history) if c <= J_star * (1 + rel)), None)


def _stats(v):
    return float(np.median(v)), float(np.min(v))


def _problem(n, start, w=None):
    """A problem as both programs name it: n links, the start posture, the running velocity weight (None:
    bench_ilqr's default for n, which the n = 3 problems and the terminal-only n = 6 chain use)."""
    return {"n": n, "start": start, "w": w}


def _finger_lq(exe, P, mode, k, reps):
    """bench_ilqr's peer solves of problem P: `reps` solves, at most k iterations (-1: its own stop)."""
    return ([exe, "--peer", str(P["n"]), P["start"], mode, str(k), str(reps)] +
            ([] if P["w"] is None else [str(P["w"])]))


def _crocoddyl(croc, P, th_stop, k, reps):
    """croc_explicit_euler's solves of problem P: `reps` solves, th_stop, at most k iterations."""
    return ([croc, "--solve", str(P["n"]), P["start"], str(th_stop), str(k), str(reps)] +
            ([] if P["w"] is None else [str(P["w"])]))


def _cap(cmd, k, J_star):
    """The first iteration limit from k up whose solve (cmd(limit)) ends within 1e-9 of J*."""
    while _run_kv(cmd(k))["cost"] > J_star * (1 + 1e-9):
        k += 1
    return k


def _instructions(cmd):
    """The instructions one solve executes: callgrind's totals for 1 and 3 solves in one process, the
    difference halved (which removes start-up, set-up and teardown; the solves from the same start are
    the same computation, so each executes the same instructions)."""
    counts = []
    for reps in (1, 3):
        with tempfile.TemporaryDirectory() as tmp:
            p = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/callgrind.out",
                                *cmd(reps)], capture_output=True, text=True, check=True)
        m = re.search(r"Collected : (\d+)", p.stderr)
        if m is None:
            raise SystemExit(f"compare_ilqr: no instruction count in callgrind's output of {cmd(reps)}")
        counts.append(int(m.group(1)))
    return (counts[1] - counts[0]) / 2


def instruction_table(plan, fl, croc, NEVER, problems, chains):
    """Per problem, capped within 1e-9 of J*: finger_lq robust and ddp (generic) and Crocoddyl."""
    if shutil.which("valgrind") is None:
        raise SystemExit("compare_ilqr: --instructions needs valgrind (apt-get install valgrind)")
    print("\nInstructions (callgrind, generic build, each solve capped within 1e-9 of J*; per pass: over "
          "finger_lq's backward passes, Crocoddyl's iterations)\n")
    print("| problem | solver | iterations (backward passes) | instructions per solve | per pass | "
          "Crocoddyl / finger_lq, per pass | to 1e-9 |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for key in problems + [f"n={n} w={w:g}" for n, w in chains]:
        P = plan[key]
        for mode in ("robust", "ddp") if key in problems else ("robust",):
            rows.append((key, f"finger_lq {mode}",
                         lambda r, P=P, m=mode: _finger_lq(fl["generic"], P, m, P[f"k_{m}"], r)))
        rows.append((key, "Crocoddyl", lambda r, P=P: _crocoddyl(croc, P, NEVER, P["k_croc"], r)))
    counted = {}
    for problem, name, cmd in rows:
        r = _run_kv(cmd(1))
        passes = int(r.get("backward_passes", r["iters"]))
        counted[(problem, name)] = (int(r["iters"]), passes, _instructions(cmd))
    for (problem, name), (steps, passes, ins) in counted.items():
        ratio_pass = ratio_solve = ""
        if name != "Crocoddyl":
            _, cp, ci = counted[(problem, "Crocoddyl")]
            ratio_pass, ratio_solve = f"{ci / cp / (ins / passes):.1f}x", f"{ci / ins:.1f}x"
        print(f"| {problem} | {name} | {steps} ({passes}) | {ins / 1e6:.2f} M | {ins / passes / 1e6:.3f} M | "
              f"{ratio_pass} | {ratio_solve} |", flush=True)


def peer_compare(args):
    """Crocoddyl SolverDDP (C++, explicit Euler, reg_min = init_reg = 1e-20) against finger_lq, interleaved.

    Per problem (n = 3, N = 500, r = 1e-4: the paper's free phase and the start (70, 45, 20) deg):
    J* is the lowest final cost of all the solvers' default stops (each within 1e-9 of it, or the
    comparison is void: printed). "To 1e-9": a solve capped at the first iteration whose cost is within
    1e-9 relative of J* (the same accuracy for both; Crocoddyl's iterates do not depend on th_stop, so
    one count serves tuned and tight); "per iteration": that time over that count. "To its stop": the
    solver's own stopping test (finger_lq's defaults; Crocoddyl th_stop 1e-18 "tuned" or 1e-26 "tight",
    on sum_k |Q_u,k|^2). Each round runs every configuration `reps` times in one process, the rounds
    one after another: medians and minima over all solves, ratios of medians and of minima.
    """
    import os

    d = args.peer
    fl = {"generic": f"{d}/bench_ilqr-generic", "native": f"{d}/bench_ilqr-native"}
    croc = f"{d}/croc_explicit_euler"
    TUNED, TIGHT, NEVER = 1e-18, 1e-26, 1e-300
    load0 = os.getloadavg()
    print(f"# like-for-like peer comparison, n = 3, N = 500, dt = 1e-3, r = 1e-4; load {load0[0]:.2f} "
          f"{load0[1]:.2f} {load0[2]:.2f} (1, 5, 15 min) at the start")
    # The same model: M(q) and F(x, u) of both programs at three states.
    for n in (3, 6) + ((12,) if args.n12 else ()):
        a, b = _check_lines([fl["generic"], "--peer-check", str(n)]), _check_lines([croc, "--check", str(n)])
        eM = max(np.abs(x[0] - y[0]).max() / np.abs(x[0]).max() for x, y in zip(a, b))
        eF = max(np.abs(x[1] - y[1]).max() / np.abs(x[1]).max() for x, y in zip(a, b))
        print(f"model check n = {n}: max rel. difference M {eM:.1e}, F = (v, a) {eF:.1e}")

    problems = ["paper", "second"]
    # Iterates and optima (untimed): one solve each.
    plan = {}
    for start in problems:
        P = _problem(3, start)
        runs = {
            "finger_lq robust": _run_kv(_finger_lq(fl["generic"], P, "robust", -1, 1)),
            "finger_lq ddp": _run_kv(_finger_lq(fl["generic"], P, "ddp", -1, 1)),
            "Crocoddyl tuned": _run_kv(_crocoddyl(croc, P, TUNED, 1000, 1)),
            "Crocoddyl tight": _run_kv(_crocoddyl(croc, P, TIGHT, 1000, 1)),
        }
        J_star = min(r["cost"] for r in runs.values())
        print(f"\n{start}: J* = {J_star:.12e}")
        for name, r in runs.items():
            k = _first_within(r["history"], J_star)
            print(f"  {name}: stops after {int(r['iters'])} iterations, cost {r['cost']:.12e} "
                  f"({r['cost'] / J_star - 1:.1e} above J*), within 1e-9 of J* at iteration {k}")
        # The iteration limit that ends within 1e-9 of J*: from the history's index upwards (finger_lq's
        # history indexes the steps taken; an end-game Newton trial rejected at alpha = 1 is a loop
        # iteration without a step, and the limit counts loop iterations).
        plan[start] = {**P, "J*": J_star, "runs": runs}
        for mode in ("robust", "ddp"):
            plan[start][f"k_{mode}"] = _cap(lambda k: _finger_lq(fl["generic"], P, mode, k, 1),
                                            _first_within(runs[f"finger_lq {mode}"]["history"], J_star), J_star)
        plan[start]["k_croc"] = _cap(lambda k: _crocoddyl(croc, P, NEVER, k, 1),
                                     _first_within(runs["Crocoddyl tight"]["history"], J_star), J_star)
        print(f"  iteration limits that end within 1e-9: finger_lq robust {plan[start]['k_robust']}, ddp "
              f"{plan[start]['k_ddp']}; Crocoddyl {plan[start]['k_croc']}")

    # --n12: the uniform chains with bench_ilqr's running velocity weight (well posed; BENCHMARKS.md, "Longer
    # chains"), n = 6 and 12, each solver to its own stop and capped within 1e-9 of J*, as the n = 3 problems.
    chains = [(6, W_CHAIN), (12, W_CHAIN)] if args.n12 else []
    for n, w in chains:
        key = f"n={n} w={w:g}"
        P = _problem(n, "paper", w)
        runs = {"finger_lq robust": _run_kv(_finger_lq(fl["generic"], P, "robust", -1, 1)),
                "Crocoddyl tuned": _run_kv(_crocoddyl(croc, P, TUNED, 1000, 1)),
                "Crocoddyl tight": _run_kv(_crocoddyl(croc, P, TIGHT, 1000, 1))}
        J_star = min(r["cost"] for r in runs.values())
        print(f"\n{key}: J* = {J_star:.12e}")
        for name, r in runs.items():
            print(f"  {name}: stops after {int(r['iters'])} iterations, cost {r['cost']:.12e} "
                  f"({r['cost'] / J_star - 1:.1e} above J*), within 1e-9 of J* at iteration "
                  f"{_first_within(r['history'], J_star)}")
        plan[key] = {**P, "J*": J_star,
                     "k_robust": _cap(lambda k: _finger_lq(fl["generic"], P, "robust", k, 1),
                                      _first_within(runs["finger_lq robust"]["history"], J_star), J_star),
                     "k_croc": _cap(lambda k: _crocoddyl(croc, P, NEVER, k, 1),
                                    _first_within(runs["Crocoddyl tight"]["history"], J_star), J_star)}
        print(f"  iteration limits that end within 1e-9: finger_lq robust {plan[key]['k_robust']}; Crocoddyl "
              f"{plan[key]['k_croc']}")

    if args.instructions:
        instruction_table(plan, fl, croc, NEVER, problems, chains)
    if args.rounds == 0:
        return
    # The timed configurations: (label, command); all interleaved round by round.
    configs = []
    reps = args.reps
    for start in problems:
        P = plan[start]
        for build in ("generic", "native"):
            for mode in ("robust", "ddp"):
                k = P[f"k_{mode}"]
                configs.append(((start, f"finger_lq {mode} {build}", "to 1e-9", k),
                                _finger_lq(fl[build], P, mode, k, reps)))
                configs.append(((start, f"finger_lq {mode} {build}", "stop", None),
                                _finger_lq(fl[build], P, mode, -1, reps)))
        configs.append(((start, "Crocoddyl", "to 1e-9", P["k_croc"]), _crocoddyl(croc, P, NEVER, P["k_croc"], reps)))
        for name, th in (("tuned", TUNED), ("tight", TIGHT)):
            configs.append(((start, f"Crocoddyl {name}", "stop", None), _crocoddyl(croc, P, th, 1000, reps)))
    if args.n6:  # per iteration only: 20 iterations of each from zero torque (neither converges in 20)
        P = _problem(6, "paper")
        for build in ("generic", "native"):
            configs.append((("n=6", f"finger_lq robust {build}", "20 iterations", 20),
                            _finger_lq(fl[build], P, "robust", 20, reps)))
        configs.append((("n=6", "Crocoddyl", "20 iterations", 20), _crocoddyl(croc, P, NEVER, 20, reps)))
    for n, w in chains:
        key = f"n={n} w={w:g}"
        P = plan[key]
        for build in ("generic", "native"):
            configs.append(((key, f"finger_lq robust {build}", "to 1e-9", P["k_robust"]),
                            _finger_lq(fl[build], P, "robust", P["k_robust"], reps)))
            configs.append(((key, f"finger_lq robust {build}", "stop", None),
                            _finger_lq(fl[build], P, "robust", -1, reps)))
        configs.append(((key, "Crocoddyl", "to 1e-9", P["k_croc"]), _crocoddyl(croc, P, NEVER, P["k_croc"], reps)))
        configs.append(((key, "Crocoddyl tuned", "stop", None), _crocoddyl(croc, P, TUNED, 1000, reps)))
    times = {key: [] for key, _ in configs}  # wall time [ms]
    cpus = {key: [] for key, _ in configs}  # the solving thread's CPU time [ms]
    iters, steps = {}, {}
    loads = []
    for rnd in range(args.rounds):
        for key, cmd in configs:
            r = _run_kv(cmd)
            times[key] += r["times_ms"]
            cpus[key] += r["cpu_ms"]
            # per iteration: over finger_lq's backward passes (bench_ilqr's convention: every one, the
            # last, converged or capped, one included), over Crocoddyl's iterations (one backward pass each)
            iters[key] = int(r.get("backward_passes", r["iters"]))
            steps[key] = int(r["iters"])
        loads.append(os.getloadavg()[0])
        print(f"round {rnd + 1}/{args.rounds} done, load {loads[-1]:.2f}", flush=True)
    load1 = os.getloadavg()
    print(f"\nload at the end {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}; 1-min load after each round: "
          + " ".join(f"{x:.1f}" for x in loads))

    print(f"\n{args.rounds} rounds x {args.reps} solves per configuration; (median; min) of all solves; wall "
          "time and the solving thread's CPU time\n")
    print("| start | solver | run | iterations (backward passes) | wall [ms] | per iteration, wall [us] | "
          "CPU [ms] | per iteration, CPU [us] |")
    print("|---|---|---|---|---|---|---|---|")
    for key in times:
        start, name, run, _ = key
        med, lo = _stats(times[key])
        cmed, clo = _stats(cpus[key])
        it = iters[key]
        print(f"| {start} | {name} | {run} | {steps[key]} ({it}) | {med:.2f}; {lo:.2f} | "
              f"{med * 1e3 / it:.1f}; {lo * 1e3 / it:.1f} | "
              f"{cmed:.2f}; {clo:.2f} | {cmed * 1e3 / it:.1f}; {clo * 1e3 / it:.1f} |")

    def ratio(a, b, per_iter=False):
        return _ratio(times, a, b, per_iter) + " (CPU " + _ratio(cpus, a, b, per_iter) + ")"

    def _ratio(table, a, b, per_iter):
        (ma, la), (mb, lb) = _stats(table[a]), _stats(table[b])
        if per_iter:
            ma, la, mb, lb = ma / iters[a], la / iters[a], mb / iters[b], lb / iters[b]
        return f"{ma / mb:.1f}x; {la / lb:.1f}x"

    print("\nRatios Crocoddyl / finger_lq, wall time (of medians; of minima), then CPU time\n")
    print("| start | finger_lq | per iteration | to 1e-9 | to its stop, Crocoddyl tuned | "
          "to its stop, Crocoddyl tight |")
    print("|---|---|---|---|---|---|")
    for start in problems:
        c9 = (start, "Crocoddyl", "to 1e-9", plan[start]["k_croc"])
        for build in ("generic", "native"):
            for mode in ("robust", "ddp"):
                f9 = (start, f"finger_lq {mode} {build}", "to 1e-9", plan[start][f"k_{mode}"])
                fs = (start, f"finger_lq {mode} {build}", "stop", None)
                print(f"| {start} | {mode} {build} | {ratio(c9, f9, True)} | {ratio(c9, f9)} | "
                      f"{ratio((start, 'Crocoddyl tuned', 'stop', None), fs)} | "
                      f"{ratio((start, 'Crocoddyl tight', 'stop', None), fs)} |")
    if args.n6:
        c = ("n=6", "Crocoddyl", "20 iterations", 20)
        for build in ("generic", "native"):
            f6 = ("n=6", f"finger_lq robust {build}", "20 iterations", 20)
            print(f"| n = 6 | robust {build} | {ratio(c, f6, True)} "
                  "| | | |")
    for n, w in chains:
        key = f"n={n} w={w:g}"
        c9 = (key, "Crocoddyl", "to 1e-9", plan[key]["k_croc"])
        for build in ("generic", "native"):
            f9 = (key, f"finger_lq robust {build}", "to 1e-9", plan[key]["k_robust"])
            fs = (key, f"finger_lq robust {build}", "stop", None)
            print(f"| {key} | robust {build} | {ratio(c9, f9, True)} | {ratio(c9, f9)} | "
                  f"{ratio((key, 'Crocoddyl tuned', 'stop', None), fs)} | |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bench", default="build/ilqr/benchmarks/bench_ilqr", help="path of the bench_ilqr binary")
    ap.add_argument("--n", type=int, default=3)
    ap.add_argument("--N", type=int, default=500)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--skip-numpy", action="store_true")
    ap.add_argument("--croc-threads", type=int, default=1, help="Crocoddyl's ShootingProblem.nthreads")
    ap.add_argument("--peer", help="folder of benchmarks/peer/build.sh's programs: the like-for-like comparison")
    ap.add_argument("--rounds", type=int, default=7, help="--peer: interleaved rounds (0: none)")
    ap.add_argument("--instructions", action="store_true",
                    help="--peer: also each solver's instructions per solve and per pass (callgrind)")
    ap.add_argument("--n6", action="store_true", help="--peer: also n = 6 per iteration")
    ap.add_argument("--n12", action="store_true",
                    help=f"--peer: also the uniform n = 6 and n = 12 chains with the running velocity weight "
                         f"{W_CHAIN:g} (well posed): per iteration, to 1e-9 and to the stops")
    args = ap.parse_args()
    if args.peer:
        if args.reps == 5:  # --reps' default is the older comparison's
            args.reps = 3
        return peer_compare(args)
    n, N, dt, r = args.n, args.N, 1e-3, 1e-4
    x0, target, lengths, masses = paper_problem(n)

    print(f"# iLQR comparison, n = {n}, N = {N}, dt = {dt}, r = {r}")
    # finger_lq on both schemes
    ours_si = run_bench(args.bench, "--semi-implicit", n, N)
    ours_ex = run_bench(args.bench, "--explicit", n, N)
    print(f"finger_lq semi-implicit: {ours_si}")
    print(f"finger_lq explicit:      {ours_ex}")

    rows = []
    try:
        import crocoddyl  # noqa: F401

        problem, model = crocoddyl_problem(x0, target, lengths, masses, N, dt, r, args.croc_threads)
        errM, errC = check_pinocchio_matches(model, lengths, masses)
        print(f"Pinocchio chain vs finger_lq: rel err M {errM:.1e}, C {errC:.1e}")
        J_star = ours_si["cost"]
        # per iteration: a fixed 10-iteration solve
        t10 = sorted(crocoddyl_solve(problem, x0, N, n, 10)[0] for _ in range(args.reps))[args.reps // 2]
        _, _, it10 = crocoddyl_solve(problem, x0, N, n, 10)
        # to the optimum: the smallest maxiter within 1e-9 relative of finger_lq's optimum
        # (a coarse search: each try is a solve from scratch; Crocoddyl converges linearly here)
        reach, c = None, float("nan")
        for maxiter in (5, 10, 20, 50, 100, 200, 400):
            _, c, it = crocoddyl_solve(problem, x0, N, n, maxiter)
            if abs(c - J_star) <= 1e-9 * J_star:
                reach = maxiter
                break
        if reach is None:
            print(f"Crocoddyl: not within 1e-9 of finger_lq's optimum after 400 iterations: cost {c:.6e} "
                  f"({(c / J_star - 1) * 100:.1f} % above); time to optimum > {400 * t10 / max(it10, 1) * 1e3:.0f} ms")
        croc_iter_us = t10 / max(it10, 1) * 1e6
        if reach is not None:
            t_opt = sorted(crocoddyl_solve(problem, x0, N, n, reach)[0] for _ in range(args.reps))[args.reps // 2]
            _, c_opt, _ = crocoddyl_solve(problem, x0, N, n, reach)
        else:
            t_opt, c_opt = float("nan"), float("nan")
        print(f"Crocoddyl DDP (semi-implicit): {croc_iter_us:.1f} us/iter, optimum within 1e-9 after {reach} "
              f"iterations in {t_opt * 1e3:.2f} ms, cost {c_opt:.12e} (finger_lq {J_star:.12e})")
        rows.append((f"Crocoddyl SolverDDP (semi-implicit Euler, nthreads {args.croc_threads})", croc_iter_us, reach, t_opt * 1e3, c_opt,
                     ours_si["iter_us"], ours_si["solve_ms"]))
    except ImportError:
        print("crocoddyl not installed: skipped (pip install crocoddyl)")

    if not args.skip_numpy:
        t, J, iters = numpy_ilqr(x0, target, n, N, dt, r)
        print(f"NumPy iLQR (explicit): {iters} iterations, {t * 1e3:.1f} ms, cost {J:.12e}")
        rows.append(("NumPy iLQR (explicit Euler)", t / max(iters, 1) * 1e6, iters, t * 1e3, J,
                     ours_ex["iter_us"], ours_ex["solve_ms"]))

    print("\n| peer | peer us/iter | peer iters to optimum | peer ms to optimum | peer cost | "
          "finger_lq us/iter | finger_lq ms to optimum | ratio per iter | ratio to optimum |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, piter, pit, pms, pc, oiter, oms in rows:
        print(f"| {name} | {piter:.1f} | {pit} | {pms:.2f} | {pc:.10e} | {oiter:.1f} | {oms:.2f} | "
              f"{piter / oiter:.1f}x | {pms / oms:.1f}x |")


if __name__ == "__main__":
    main()
