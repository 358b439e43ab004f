// iLQR timings for BENCHMARKS.md: time per solve and per iteration for N = 100, 500, 2000 and
// n = 3, 6, 12 (fixed-size chains), with the per-node cost of each stage (derivatives A_k, B_k;
// backward pass incl. the adjoint gradient; forward pass / line search), plus the three modes
// on the paper's free phase. Figures, never assertions.
//
//   bench_ilqr            all tables
//   bench_ilqr --quick    fewer repetitions
//   bench_ilqr --modes    the three modes on the paper's free phase and the DDP second derivatives
//   bench_ilqr --optimum  iterations and time to 1e-9 relative of the optimum, each mode (and robust
//                         with its end game off), the paper's start and a second one (n = 3, N = 500)
//   bench_ilqr --explicit|--semi-implicit n N [reps [w]]   one key=value line (for compare_ilqr.py; median of
//                         reps solves, default 15; w: the uniform chains' running velocity weight, default
//                         kWellPosedVelocityWeight for n = 12, 0 for n = 6)
//   bench_ilqr --peer n start mode max_iterations reps [w]   explicit Euler, N = 500: each solve's time, the
//                         iterations, cost and cost history (compare_ilqr.py against Crocoddyl; start:
//                         paper or second (n = 3 only), mode: robust or ddp, max_iterations -1: the default
//                         limit; n = 3, 6 or 12, w as above)
//   bench_ilqr --peer-check n   M(q) and F(x, u) at three states (compare_ilqr.py checks the peer's model)
//   bench_ilqr --dynamic [solves [6]]   the run-time-sized engine (Ilqr<Dynamic>, Python's engine="dynamic")
//                         against the fixed-size one on the same problem (robust, from zero torque, N = 500;
//                         n = 3: the paper's free phase; with 6, also n = 6), their solves interleaved one by one
//                         (default 45 each); medians and their ratio (issue 17, item 1)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <utility>
#include <vector>

#include "bench_timer.hpp"
#include "finger_lq/control/ilqr.hpp"

using namespace finger_lq;

namespace {
const double deg = M_PI / 180.0;

// The uniform chains' running velocity weight w [per (rad/s)^2 per s, a diagonal of Q's velocity block]: J gains
// 1/2 dt w |thetadot_k|^2 per step. Without it (terminal posture and effort only) the optimum whirls the light
// distal links (11 g on 1.4 cm for n = 12), whose torque costs almost nothing: 37 (n = 6) and 70-250 rad/s
// (n = 12), on any grid (dt = 1, 0.5, 0.25 ms alike). Such motions are unstable open loop (the rollout's
// sensitivity |Phi(N, 0)| 1e4 for n = 6, 1e8 for n = 12), so Gauss-Newton's model holds only for tiny steps
// (n = 12 crawls to the iteration limit) and the same controls applied to the continuous chain (RK4, 10
// substeps per step) end 30-50 (n = 6) to 87-220 (n = 12) away from the target in x. With w = 1e-8 a joint
// speed of 1 rad/s costs what a torque of sqrt(w / r) = 10 mN m costs (the task's peak torque): the optimum is
// a smooth curl (joint speeds <= 0.8 rad/s, |Phi(N, 0)| <= 154) that the continuous chain follows to explicit
// Euler's O(dt) error (RK4 of its controls ends 2e-3 (n = 6) and 8e-3 (n = 12) from x*). BENCHMARKS.md,
// "Longer chains, continued". n = 12 uses it by default; n = 6 keeps the terminal-only problem (its rows show
// the end game's stall trigger) unless a weight is given.
constexpr double kWellPosedVelocityWeight = 1e-8;

template <int N>
struct Problem {
  Chain<N> chain;
  Vec<2 * N> x0, target;
  double velocity_weight;  //!< w above; 0: the terminal-only problem (always for n = 3)
  //! `second`: n = 3 from a second start posture (70, 45, 20) deg, also at rest ~4 cm from the surface.
  //! `w` < 0: the default velocity weight (kWellPosedVelocityWeight for n = 12, else 0).
  explicit Problem(bool second = false, double w = -1)
      : chain(N == 3 ? ChainParams::paper() : ChainParams::uniform(N)),
        velocity_weight(N == 3 ? 0.0 : w >= 0 ? w : N == 12 ? kWellPosedVelocityWeight : 0.0) {
    x0.setZero();
    target.setZero();
    if (N == 3) {
      if (second)
        x0.template head<3>() << 70 * deg, 45 * deg, 20 * deg;
      else
        x0.template head<3>() << 78.41 * deg, 28.04 * deg, 28.09 * deg;
      target.template head<3>() << 60 * deg, 30 * deg, 36.8699 * deg;
    } else {
      // A curl of the same size per joint as the paper's move (~20 deg in total over the chain).
      for (int i = 0; i < N; ++i) {
        x0[i] = (i == 0 ? 78.41 : 28.0 * 3 / N) * deg;
        target[i] = (i == 0 ? 60.0 : 33.0 * 3 / N) * deg;
      }
    }
  }
  //! terminal_and_effort (r = 1e-4), plus the running velocity weight.
  QuadraticCost<2 * N, N> cost() const {
    auto c = QuadraticCost<2 * N, N>::terminal_and_effort(target, 1e-4);
    c.Q.template bottomRightCorner<N, N>().diagonal().setConstant(velocity_weight);
    return c;
  }
};

// compare_ilqr.py's finger_lq side of the Crocoddyl comparison: `reps` solves of one problem from zero
// torque, the same solver object each time (as a user re-solving would), one key=value line.
template <int N>
int peer_solves(bool second, IlqrMode mode, int max_iterations, int reps, double w = -1) {
  const Problem<N> P(second, w);
  const EulerChainModel<N> model(P.chain);
  IlqrSettings s;
  s.mode = mode;
  if (max_iterations >= 0) s.max_iterations = max_iterations;
  Ilqr<N> solver(model, P.cost(), 1e-3, 500, s);
  std::vector<double> ms, cpu;
  // This thread's CPU time besides the wall time: on the loaded shared machine it leaves out the time the
  // solve waits for a core.
  auto cpu_ms = [] {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
  };
  for (int r = 0; r < reps; ++r) {
    const double c0 = cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    solver.solve(P.x0);
    ms.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3);
    cpu.push_back(cpu_ms() - c0);
  }
  const auto& res = solver.result();
  std::printf("iters=%d backward_passes=%zu cost=%.17e converged=%d times_ms=", res.iterations, res.trace.size(),
              res.cost, res.converged());
  for (std::size_t i = 0; i < ms.size(); ++i) std::printf(i ? ",%.6f" : "%.6f", ms[i]);
  std::printf(" cpu_ms=");
  for (std::size_t i = 0; i < cpu.size(); ++i) std::printf(i ? ",%.6f" : "%.6f", cpu[i]);
  std::printf(" history=");
  for (std::size_t i = 0; i < res.cost_history.size(); ++i) std::printf(i ? ",%.17e" : "%.17e", res.cost_history[i]);
  std::printf("\n");
  return 0;
}

// M(q) and F(x, u) = (thetadot, thetaddot) at three states, full precision, for the peer's model check.
template <int N>
int peer_check() {
  const Chain<N> chain(N == 3 ? ChainParams::paper() : ChainParams::uniform(N));
  for (int s = 0; s < 3; ++s) {
    Vec<2 * N> x;
    Vec<N> u;
    for (int i = 0; i < N; ++i) {
      x[i] = std::sin(1.0 + i + 2.0 * s);
      x[N + i] = 0.5 * std::cos(2.0 + i + s);
      u[i] = 0.01 * std::sin(3.0 + i * s);
    }
    const Mat<N, N> M = chain.mass_matrix(x.template head<N>());
    const Vec<2 * N> F = free_dynamics(chain, x, u);
    std::printf("M=");
    for (int i = 0; i < N * N; ++i) std::printf(i ? ",%.17e" : "%.17e", M(i / N, i % N));
    std::printf(" F=");
    for (int i = 0; i < 2 * N; ++i) std::printf(i ? ",%.17e" : "%.17e", F[i]);
    std::printf("\n");
  }
  return 0;
}

#ifndef BENCH_ILQR_PEER_ONLY  // the other tables (build/peer builds without them: a 4x shorter compile)

// The run-time-sized engine against the fixed-size one: the same problem (Problem<N>), the same settings, their
// solves alternating so that the machine's load falls on both alike; the median of each and their ratio.
template <int N>
void dynamic_against_fixed(int solves) {
  const Problem<N> P;
  const auto cost = P.cost();
  Ilqr<N> fixed(EulerChainModel<N>(P.chain), cost, 1e-3, 500);
  const Chain<Dynamic> chain(P.chain.params());
  const VecX x0 = P.x0, target = P.target;
  auto dcost = QuadraticCost<Dynamic, Dynamic>::terminal_and_effort(target, 1e-4);
  dcost.Q = cost.Q;
  Ilqr<Dynamic> dynamic(EulerChainModel<Dynamic>(chain), dcost, 1e-3, 500);
  auto ms = [](auto& solver, const auto& x) {
    const auto t0 = std::chrono::steady_clock::now();
    solver.solve(x);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3;
  };
  std::vector<double> tf, td;
  for (int r = 0; r < solves; ++r) {
    tf.push_back(ms(fixed, P.x0));
    td.push_back(ms(dynamic, x0));
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double mf = median(tf), md = median(td);
  const auto &rf = fixed.result(), &rd = dynamic.result();
  std::printf("| n=%d | Ilqr<%d> | %d | %s | %.15e | %.3f | |\n", N, N, rf.iterations, to_string(rf.status), rf.cost, mf);
  std::printf("| n=%d | Ilqr<Dynamic> | %d | %s | %.15e | %.3f | %.2fx |\n", N, rd.iterations, to_string(rd.status),
              rd.cost, md, md / mf);
}

struct Row {
  int n, horizon, iterations;
  const char* status;
  double solve_ms, iter_us, deriv_ns_node, backward_ns_node, forward_ns_node, cost;
};

template <int N, template <int> class ModelT = EulerChainModel>
Row run(int horizon, IlqrMode mode, int reps, double w = -1) {
  Problem<N> P(false, w);
  const ModelT<N> model(P.chain);
  const auto cost = P.cost();
  IlqrSettings s;
  s.mode = mode;
  // N steps of 1 ms: horizons of 0.1, 0.5 and 2 s.
  IlqrSolver<ModelT<N>> solver(model, cost, 1e-3, horizon, s);
  std::vector<double> times;
  Row row{};
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto& res = solver.solve(P.x0);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    double d = 0, b = 0, f = 0;
    for (const auto& it : res.trace) {
      d += it.derivatives_s;
      b += it.backward_s;
      f += it.forward_s;
    }
    const double iters = static_cast<double>(res.trace.size());
    row = Row{N,
              horizon,
              res.iterations,
              to_string(res.status),
              0,
              0,
              d / iters / horizon * 1e9,
              b / iters / horizon * 1e9,
              f / std::max(1.0, iters - 1) / horizon * 1e9,
              res.cost};
  }
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
  row.solve_ms = times[times.size() / 2] * 1e3;
  // Per iteration: solve time over the backward passes run (each iteration runs one).
  row.iter_us = row.solve_ms * 1e3 / std::max(1, row.iterations + 1);
  return row;
}

// One machine-readable line for compare_ilqr.py: key=value pairs.
template <template <int> class ModelT>
int one_line(int n, int horizon, int reps, double w) {
  Row r{};
  if (n == 3)
    r = run<3, ModelT>(horizon, IlqrMode::Robust, reps);
  else if (n == 6)
    r = run<6, ModelT>(horizon, IlqrMode::Robust, reps, w);
  else if (n == 12)
    r = run<12, ModelT>(horizon, IlqrMode::Robust, reps, w);
  else
    return 2;
  std::printf("iters=%d solve_ms=%.6f iter_us=%.6f backward_ns_node=%.3f cost=%.15e converged=%d\n", r.iterations,
              r.solve_ms, r.iter_us, r.backward_ns_node, r.cost, std::strcmp(r.status, "converged") == 0);
  return 0;
}

// Iterations and time to the optimum (n = 3, N = 500): each mode from zero torque, median of `reps`
// solves; "to 1e-9" is the first iteration whose cost is within 1e-9 relative of the lowest
// converged cost of all modes (every mode converges to the same minimum, test_ilqr).
void print_optimum(int reps) {
  std::printf(
      "| start | mode | iters (stop) | iters to 1e-9 | second-order iters | solve [ms] | per iter [us] | backward "
      "[ns/node] | forward [ns/node] | cost |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (bool second : {false, true}) {
    const Problem<3> P(second);
    const EulerChainModel<3> model(P.chain);
    const auto cost = QuadraticCost<6, 3>::terminal_and_effort(P.target, 1e-4);
    struct Variant {
      const char* name;
      IlqrMode mode;
      bool end_game;
    };
    const Variant variants[] = {{"robust", IlqrMode::Robust, true},
                                {"robust, end game off", IlqrMode::Robust, false},
                                {"ddp", IlqrMode::Ddp, false},
                                {"paper", IlqrMode::Paper, false}};
    std::vector<IlqrResult<6, 3>> results;
    std::vector<double> ms;
    double best = INFINITY;
    for (const Variant& v : variants) {
      IlqrSettings s;
      s.mode = v.mode;
      s.end_game = v.end_game;
      Ilqr<3> solver(model, cost, 1e-3, 500, s);
      std::vector<double> t;
      for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        solver.solve(P.x0);
        t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3);
      }
      std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
      ms.push_back(t[t.size() / 2]);
      results.push_back(solver.result());
      if (results.back().converged()) best = std::min(best, results.back().cost);
    }
    for (std::size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      int to_optimum = -1, second_order = 0;
      for (std::size_t k = 0; k < r.cost_history.size() && to_optimum < 0; ++k)
        if (r.cost_history[k] <= best * (1 + 1e-9)) to_optimum = static_cast<int>(k);
      double b = 0, f = 0;
      for (const auto& it : r.trace) {
        second_order += it.second_order;
        b += it.backward_s;
        f += it.forward_s;
      }
      const double iters = static_cast<double>(r.trace.size());
      std::printf("| %s | %s | %d (%s) | %d | %d | %.2f | %.1f | %.0f | %.0f | %.9e |\n",
                  second ? "(70, 45, 20) deg" : "paper", variants[i].name, r.iterations, to_string(r.status),
                  to_optimum, second_order, ms[i], ms[i] * 1e3 / std::max(1, r.iterations + 1), b / iters / 500 * 1e9,
                  f / std::max(1.0, iters - 1) / 500 * 1e9, r.cost);
    }
  }
}

void print(const Row& r) {
  std::printf("| n=%-2d | %5d | %4d | %-10s | %9.2f | %9.1f | %7.0f | %7.0f | %7.0f | %.6e |\n", r.n, r.horizon,
              r.iterations, r.status, r.solve_ms, r.iter_us, r.deriv_ns_node, r.backward_ns_node, r.forward_ns_node,
              r.cost);
}

// The backward pass alone, per node: a solve limited to 0 iterations runs one rollout, one
// linearisation and one backward pass; the stage time is read from the trace.
template <int N>
double backward_ns_per_node(int horizon) {
  Problem<N> P;
  const EulerChainModel<N> model(P.chain);
  IlqrSettings s;
  s.max_iterations = 0;
  Ilqr<N> solver(model, P.cost(), 1e-3, horizon, s);
  std::vector<double> v;
  for (int r = 0; r < 51; ++r) v.push_back(solver.solve(P.x0).trace[0].backward_s / horizon * 1e9);
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Full DDP's second derivatives per node: the analytic contraction (free_dynamics_second_order)
// against central differences of the analytic Jacobians (4n extra linearisations), same inputs,
// median of 51 batches of 1000 calls; returns {analytic ns, differences ns}.
template <int N>
std::pair<double, double> second_order_ns() {
  Problem<N> P;
  const EulerChainModel<N> model(P.chain);
  Vec<2 *N> x = P.x0, p;
  Vec<N> u;
  for (int i = 0; i < N; ++i) {
    x[N + i] = 0.3 * std::sin(i + 1.0);
    u[i] = 0.01 * std::cos(i + 2.0);
  }
  for (int i = 0; i < 2 * N; ++i) p[i] = std::sin(3.0 * i + 1);
  Mat<2 * N, 2 * N> Hxx;
  Mat<N, 2 * N> Hux;
  double sink = 0;
  auto median_ns = [&](auto&& call) {
    std::vector<double> v;
    for (int r = 0; r < 51; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < 1000; ++k) {
        call();
        sink += Hxx(0, 0);
      }
      v.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 1000 * 1e9);
    }
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double analytic = median_ns([&] { model.second_order(x, u, 1e-3, p, Hxx, Hux); });
  const double differences = median_ns([&] { detail::second_order_by_differences(model, x, u, 1e-3, p, Hxx, Hux); });
  if (sink == 12345.678) std::printf(" ");  // keeps the calls from being optimised away
  return {analytic, differences};
}

void print_second_order() {
  std::printf("\n## Full DDP's second derivatives per node (median of 51 x 1000 calls)\n\n");
  std::printf("| n | analytic [ns] | central differences of the Jacobians [ns] | ratio |\n|---|---|---|---|\n");
  const auto r3 = second_order_ns<3>(), r6 = second_order_ns<6>(), r12 = second_order_ns<12>();
  for (const auto& [n, r] : {std::pair{3, r3}, std::pair{6, r6}, std::pair{12, r12}})
    std::printf("| %d | %.0f | %.0f | %.1fx |\n", n, r.first, r.second, r.second / r.first);
}
#endif  // BENCH_ILQR_PEER_ONLY
}  // namespace

int main(int argc, char** argv) {
  if ((argc == 7 || argc == 8) && std::strcmp(argv[1], "--peer") == 0) {
    const int n = std::atoi(argv[2]), max_it = std::atoi(argv[5]), reps = std::atoi(argv[6]);
    const bool second = std::strcmp(argv[3], "second") == 0;
    const IlqrMode mode = std::strcmp(argv[4], "ddp") == 0 ? IlqrMode::Ddp : IlqrMode::Robust;
    const double w = argc == 8 ? std::atof(argv[7]) : -1;  // the uniform chains' velocity weight
    if (n == 3) return peer_solves<3>(second, mode, max_it, reps);
    if (n == 6 && !second) return peer_solves<6>(false, mode, max_it, reps, w);
    if (n == 12 && !second) return peer_solves<12>(false, mode, max_it, reps, w);
    return 2;
  }
  if (argc == 3 && std::strcmp(argv[1], "--peer-check") == 0) {
    const int n = std::atoi(argv[2]);
    return n == 3 ? peer_check<3>() : n == 6 ? peer_check<6>() : n == 12 ? peer_check<12>() : 2;
  }
#ifndef BENCH_ILQR_PEER_ONLY
  if ((argc >= 4 && argc <= 6) &&
      (std::strcmp(argv[1], "--semi-implicit") == 0 || std::strcmp(argv[1], "--explicit") == 0)) {
    const int n = std::atoi(argv[2]), horizon = std::atoi(argv[3]), reps = argc >= 5 ? std::atoi(argv[4]) : 15;
    const double w = argc == 6 ? std::atof(argv[5]) : -1;  // the uniform chains' velocity weight
    if (reps < 1) return 2;
    return std::strcmp(argv[1], "--explicit") == 0 ? one_line<EulerChainModel>(n, horizon, reps, w)
                                                   : one_line<SemiImplicitEulerChainModel>(n, horizon, reps, w);
  }
  if ((argc >= 2 && argc <= 4) && std::strcmp(argv[1], "--dynamic") == 0) {
    const int solves = argc >= 3 ? std::atoi(argv[2]) : 45;
    std::printf("| chain | engine | iters | status | cost | median solve [ms] (%d solves, interleaved) | Dynamic / fixed |\n",
                solves);
    std::printf("|---|---|---|---|---|---|---|\n");
    dynamic_against_fixed<3>(solves);
    if (argc == 4 && std::atoi(argv[3]) == 6) dynamic_against_fixed<6>(solves);  // ~2 s a solve (~160 iterations)
    return 0;
  }
  if (argc == 2 && std::strcmp(argv[1], "--optimum") == 0) {
    print_optimum(9);
    return 0;
  }
  if (argc == 2 && std::strcmp(argv[1], "--modes") == 0) {  // the modes table and the DDP terms only
    std::printf(
        "| chain | N | iters | status | solve [ms] | per iter [us] | A,B [ns/node] | backward [ns/node] | forward "
        "[ns/node] | cost |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) {
      std::printf("%s:\n", to_string(m));
      print(run<3>(500, m, 9));
    }
    print_second_order();
    return 0;
  }
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int reps = quick ? 3 : 9;
  std::printf("## Robust (default) iLQR from zero torque, dt = 1 ms; median of %d solves\n\n", reps);
  std::printf(
      "| chain | N | iters | status | solve [ms] | per iter [us] | A,B [ns/node] | backward [ns/node] | forward "
      "[ns/node] | cost |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int horizon : {100, 500, 2000}) {
    print(run<3>(horizon, IlqrMode::Robust, reps));
    print(run<6>(horizon, IlqrMode::Robust, reps));
    print(run<12>(horizon, IlqrMode::Robust, reps));
  }
  std::printf("\n## Modes on the paper's free phase (n = 3, N = 500)\n\n");
  std::printf(
      "| chain | N | iters | status | solve [ms] | per iter [us] | A,B [ns/node] | backward [ns/node] | forward "
      "[ns/node] | cost |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) {
    std::printf("%s:\n", to_string(m));
    print(run<3>(500, m, reps));
  }
  std::printf("\n## Backward pass alone (Gauss-Newton, incl. adjoint gradient), median of 51, N = 500\n\n");
  std::printf("| n | ns/node |\n|---|---|\n");
  std::printf("| 3 | %.0f |\n", backward_ns_per_node<3>(500));
  std::printf("| 6 | %.0f |\n", backward_ns_per_node<6>(500));
  std::printf("| 12 | %.0f |\n", backward_ns_per_node<12>(500));
  print_second_order();
  return 0;
#else
  std::fprintf(stderr, "usage: bench_ilqr --peer n start mode max_iterations reps | --peer-check n\n");
  return 2;
#endif
}
