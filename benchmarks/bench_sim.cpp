// Speed of the hybrid simulator: a whole 0.6 s run (600 control steps of 1 ms) per scenario, as
// control steps per second and ns per RK4 substep, for n = 3 at compile-time and run-time size.
//   build/bench/benchmarks/bench_sim
#include <cmath>
#include <cstdio>

#include "bench_timer.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"

using namespace finger_lq;
using finger_lq::bench::do_not_optimize;
using finger_lq::bench::median_ns_per_call;

namespace {

constexpr double kDeg = M_PI / 180;

template <int N>
struct PdPress {  // PD to theta0, plus J_Phi(theta0)^T 0.1 N from step k_switch on
  Vec<N> theta0, u0;
  int k_switch;
  template <class X>
  Command<N> operator()(const X& x, double, int k) const {
    Command<N> c;
    c.tau = 0.05 * (theta0 - x.head(theta0.size())) - 0.004 * x.tail(theta0.size());
    c.controller = k < k_switch ? 0 : 1;
    if (c.controller == 1) c.tau += u0;
    return c;
  }
};

template <int N, int M>
void scenario(const char* label, const Constraint<M>& surface, SimSettings s, bool start_in_contact) {
  const Chain<N> chain(ChainParams::paper());
  s.start_in_contact = start_in_contact;
  const HybridSimulator<N, M> sim(chain, surface, s);
  Vec<N> theta0(3), start(3);
  theta0 << 60 * kDeg, 30 * kDeg, std::acos(-0.6) - 90 * kDeg;
  start << 78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg;
  PdPress<N> policy{
      theta0, constraint_jacobian(chain, Constraint<M>::paper_surface(), theta0).transpose() * Vec<M>::Constant(1, 0.1),
      start_in_contact ? 0 : 350};
  Vec<state_dim(N)> x0(6);
  x0 << (start_in_contact ? theta0 : start), Vec<N>::Zero(3);
  typename HybridSimulator<N, M>::TrajectoryT tr;
  sim.prepare(tr);
  sim.run(x0, policy, tr);
  const int events = static_cast<int>(tr.events.size());
  const double ns = median_ns_per_call(
      [&] {
        sim.run(x0, policy, tr);
        do_not_optimize(tr.samples.back().theta[0]);
      },
      11);
  const double steps = s.steps();
  std::printf("| %-34s | %8d | %6d | %9.3f | %11.0f | %8.0f |\n", label, s.substeps, events, ns * 1e-6,
              steps / (ns * 1e-9), ns / (steps * s.substeps));
}

}  // namespace

int main() {
  const auto paper = Constraint<1>::paper_surface();
  const auto far = Constraint<1>::line(Vec2(1, 0), 1.0);  // out of reach: free motion only
  std::printf("| scenario (0.6 s, dt = 1 ms)        | substeps | events | run [ms] | steps/s     | ns/substep |\n");
  std::printf("|---|---|---|---|---|---|\n");
  SimSettings s;
  scenario<3, 1>("free only, n=3 (fixed)", far, s, false);
  scenario<3, 1>("contact only, n=3 (fixed)", paper, s, true);
  scenario<3, 1>("tapping (free, impact, contact)", paper, s, false);
  s.substeps = 1;
  scenario<3, 1>("tapping", paper, s, false);
  s.substeps = 20;
  scenario<3, 1>("tapping", paper, s, false);
  s.substeps = 10;
  s.contact_model = ContactModel::Unilateral;
  scenario<3, 1>("tapping, unilateral", paper, s, false);
  s.contact_model = ContactModel::Bilateral;
  s.project = false;
  scenario<3, 1>("tapping, Baumgarte only (no projection)", paper, s, false);
  s.project = true;
  scenario<Dynamic, Dynamic>("tapping, n=3 (Dynamic), as Python", Constraint<Dynamic>::paper_surface(), s, false);
  return 0;
}
