// The actuator lag (issue 18) against the paper's direct torque, for BENCHMARKS.md: the contact design (Theorem 2,
// N = 100, paper weights with lambda_ref = 0.1, steady state on) with and without the lag, with the relative degrees
// and condition numbers the realisation finds, and the free-phase iLQR (robust mode, the paper's free phase,
// N = 500) per iteration on EulerChainModel and on LaggedChainModel. Figures, never assertions.
//   build/h/benchmarks/bench_actuator
#include <chrono>
#include <cmath>
#include <cstdio>

#include "bench_timer.hpp"
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_model.hpp"

using namespace finger_lq;
using finger_lq::bench::do_not_optimize;
using finger_lq::bench::median_ns_per_call;

namespace {
const double deg = M_PI / 180.0;
const Vec<3> theta0(60 * deg, 30 * deg, std::acos(-0.6) - M_PI / 2);
const Vec<3> start(78.41 * deg, 28.04 * deg, 28.09 * deg);

void print_design_row(const char* label, double us, const DaeRealisation& re, const LoopCheck& loop,
                      SteadyStateStatus ss) {
  std::printf("| %-12s | %8.1f | %5d | %2d | %3d | %9.3e | %9.3e | %9.3e | %6.4f | %s |\n", label, us,
              re.degrees.sigma[0], re.degrees.r[0], re.reduced_dim, re.T_condition, re.T_equilibrated_condition,
              re.singular_values.minCoeff() / re.singular_values.maxCoeff(), loop.spectral_radius, to_string(ss));
}

template <class Model>
void print_ilqr_row(const char* label, const Model& model, const typename Model::VecS& z0,
                    const QuadraticCost<Model::NX, Model::NU>& cost) {
  IlqrSolver<Model> solver(model, cost, 1e-3, 500);
  double best = 1e300;
  int iters = 0;
  double J = 0;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto& res = solver.solve(z0);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, s);
    iters = res.iterations;
    J = res.cost;
  }
  std::printf("| %-12s | %5d | %8.2f | %8.1f | %.6e |\n", label, iters, best * 1e3, best * 1e6 / (iters + 1), J);
}
}  // namespace

int main() {
  const Chain<3> chain(ChainParams::paper());
  const auto surface = Constraint<1>::paper_surface();
  auto s = ConstrainedLqSettings::paper(3, 1, 1e-3, 100);
  s.lambda_ref = VecX::Constant(1, 0.1);
  const Vec<1> lambda0(0.1);

  std::printf(
      "| contact design | time [us] | sigma | r | nr | cond(T) | cond(T equilibrated) | Gamma s_min/s_max | "
      "rho(loop) | DARE |\n|---|---|---|---|---|---|---|---|---|---|\n");
  {
    const double ns = median_ns_per_call(
        [&] { do_not_optimize(design_constrained_lq(chain, surface, theta0, lambda0, s).riccati.S[0]); }, 9);
    const auto d = design_constrained_lq(chain, surface, theta0, lambda0, s);
    print_design_row("T = 0", ns / 1e3, d.realisation, d.loop, d.steady_state.status);
  }
  for (double T : {0.01, 0.04}) {
    const ActuatorParams a = ActuatorParams::lag(T);
    const double ns = median_ns_per_call(
        [&] { do_not_optimize(design_lagged_constrained_lq(chain, surface, theta0, lambda0, a, s).riccati.S[0]); }, 9);
    const auto d = design_lagged_constrained_lq(chain, surface, theta0, lambda0, a, s);
    print_design_row(T == 0.01 ? "T = 10 ms" : "T = 40 ms", ns / 1e3, d.realisation, d.loop, d.steady_state.status);
  }
  {  // the task's design: with the terminal terms that bring the lagged finger to rest at t_final (one extra step)
    const ActuatorParams a = ActuatorParams::lag(0.04);
    const auto w = LaggedTerminalWeights::at_rest();
    const double ns = median_ns_per_call(
        [&] { do_not_optimize(design_lagged_constrained_lq(chain, surface, theta0, lambda0, a, s, w).riccati.S[0]); },
        9);
    const auto d = design_lagged_constrained_lq(chain, surface, theta0, lambda0, a, s, w);
    print_design_row("T = 40 ms, at_rest", ns / 1e3, d.realisation, d.loop, d.steady_state.status);
  }

  std::printf(
      "\n| free-phase iLQR (robust, N = 500) | iterations | solve [ms] | per iteration [us] | cost |\n"
      "|---|---|---|---|---|\n");
  {
    const EulerChainModel<3> model(chain);
    Vec<6> x0 = Vec<6>::Zero(), target = Vec<6>::Zero();
    x0.head<3>() = start;
    target.head<3>() = theta0;
    print_ilqr_row("T = 0", model, x0, QuadraticCost<6, 3>::terminal_and_effort(target, 1e-4));
  }
  for (double T : {0.01, 0.04}) {
    const LaggedChainModel<3> model(chain, ActuatorParams::lag(T));
    Vec<9> z0 = Vec<9>::Zero(), target = Vec<9>::Zero();
    z0.head<3>() = start;
    target.head<3>() = theta0;
    auto cost = QuadraticCost<9, 3>::terminal_and_effort(target, 1e-4);
    cost.Qf.bottomRightCorner<3, 3>().setZero();
    print_ilqr_row(T == 0.01 ? "T = 10 ms" : "T = 40 ms", model, z0, cost);
  }
  return 0;
}
