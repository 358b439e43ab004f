// The constrained LQ regulator (Theorem 2): the design step (linearisation + relative degrees + SVD
// realisation + Riccati sweep of eqs. 25-31 for N = 100, plus the steady-state DARE) and one control
// step of the real-time controller (ConstrainedLqController::compute, allocation-free for fixed n, m).
//   build/bench/benchmarks/bench_constrained_lq
#include <cmath>
#include <cstdio>

#include "bench_timer.hpp"
#include "finger_lq/control/constrained_lq.hpp"

using namespace finger_lq;
using finger_lq::bench::do_not_optimize;
using finger_lq::bench::median_ns_per_call;

namespace {
template <int N>
void run(const char* label, const ChainParams& params, const VecX& theta0_in, bool steady) {
  const Chain<N> chain(params);
  const int n = chain.dof();
  const Vec<N> theta0 = theta0_in;
  // The line through the fingertip, normal along x (the paper's surface when n = 3).
  const auto line = Constraint<1>::line(Vec2(1, 0), chain.fingertip(theta0).x());
  auto s = ConstrainedLqSettings::paper(n, 1, 1e-3, 100);
  s.lambda_ref = VecX::Constant(1, 0.1);
  s.steady_state = steady;
  const Vec<1> lambda0(0.1);
  const double t_lin =
      median_ns_per_call([&] { do_not_optimize(linearise_dae(chain, line, theta0, lambda0, s.linearisation).A); }, 9);
  const auto lin = linearise_dae(chain, line, theta0, lambda0, s.linearisation);
  const double t_real = median_ns_per_call([&] { do_not_optimize(realise_dae(lin.A, lin.B, lin.C, lin.D).W2); }, 9);
  const auto re = realise_dae(lin.A, lin.B, lin.C, lin.D);
  const auto cost = reduce_cost(re, lin.x0, lin.lambda0, lin.u0, s);
  const double t_ric = median_ns_per_call([&] { do_not_optimize(solve_riccati(re.Abar, re.Bbar, cost, 100).S[0]); }, 9);
  const double t_design = median_ns_per_call(
      [&] { do_not_optimize(design_constrained_lq(chain, line, theta0, lambda0, s).riccati.S[0]); }, 9);
  const auto d = design_constrained_lq(chain, line, theta0, lambda0, s);
  const ConstrainedLqController<N, 1> ctl(d);
  Vec<state_dim(N)> x = ctl.x0();
  x[0] += 1e-3;
  int k = 0;
  const double t_step = median_ns_per_call([&] {
    bench::clobber(x);  // a new measurement every step: V2^T (x - x0) may not be hoisted out of the loop
    do_not_optimize(ctl.compute(x, k));
    k = (k + 1) % 100;
  });
  std::printf("| %-16s | %9.1f | %9.1f | %9.1f | %10.1f | %5.0f |\n", label, t_lin / 1e3, t_real / 1e3, t_ric / 1e3,
              t_design / 1e3, t_step);
}

VecX bent(int n) {
  VecX q(n);
  for (int i = 0; i < n; ++i) q[i] = (i == 0 ? 60.0 : 90.0 / n) * M_PI / 180;
  return q;
}
}  // namespace

int main() {
  std::printf(
      "| chain            | linearise [us] | realise (SVD) [us] | Riccati N=100 [us] | design total [us] | compute "
      "[ns] |\n");
  std::printf("|---|---|---|---|---|---|\n");
  const VecX paper = (VecX(3) << 60 * M_PI / 180, 30 * M_PI / 180, std::acos(-0.6) - M_PI / 2).finished();
  run<3>("n=3 paper", ChainParams::paper(), paper, false);
  run<3>("n=3 paper + DARE", ChainParams::paper(), paper, true);
  run<6>("n=6", ChainParams::uniform(6), bent(6), false);
  run<12>("n=12", ChainParams::uniform(12), bent(12), false);
  return 0;
}
