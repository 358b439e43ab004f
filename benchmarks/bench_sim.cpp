// Speed of the hybrid simulator: a whole 0.6 s run (600 control steps of 1 ms) per scenario, as
// control steps per second and ns per RK4 substep, for n = 3 at compile-time and run-time size; and the
// tapping run under the task's own laws (the free-phase iLQR plan, then the contact regulator of eq. 24),
// which bench_python.py times from Python with the same laws as native policies.
//   build/bench/benchmarks/bench_sim
//   build/bench/benchmarks/bench_sim --dynamic [runs]   the tapping run (bilateral and unilateral) by
//       HybridSimulator<3, 1> and by the run-time-sized HybridSimulator<Dynamic, Dynamic> (Python's simulate),
//       runs interleaved one by one (default 31 each): medians and their ratio (issue 17, item 1)
#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "bench_timer.hpp"
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"
#include "finger_lq/task_config.hpp"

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

void print_row(const char* label, const SimSettings& s, int events, double ns) {
  const double steps = s.steps();
  std::printf("| %-34s | %8d | %6d | %9.3f | %11.0f | %8.0f |\n", label, s.substeps, events, ns * 1e-6,
              steps / (ns * 1e-9), ns / (steps * s.substeps));
}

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
  print_row(label, s, events, ns);
}

// The tapping run under the task's laws (cpp/src/task/: contact_design_stage.hpp, free_phase_stage.hpp,
// simulation_stage.hpp) for the paper's task without the surface-clearance penalty (Python's Ilqr has none):
// the plan of eq. 53 over the steps to t_contact until t_switch, then eq. 24 designed over the steps from there.
// The laws are built outside the timed region; bench_python.py and python/tests/test_native_policy.py build the
// same from Python (the test: run_task's series bit for bit).
void task_laws_scenario() {
  const TaskConfig cfg = TaskConfig::paper();
  const Chain<3> chain(cfg.chain);
  const auto surface = Constraint<1>::line(cfg.surface_normal, cfg.surface_offset);
  const int k_switch = cfg.step_of(cfg.t_switch), k_contact = cfg.step_of(cfg.t_contact);
  ConstrainedLqSettings lq = ConstrainedLqSettings::paper(3, 1, cfg.dt, cfg.steps_total() - k_switch);
  lq.linearisation.projection = cfg.project_theta0 ? EquilibriumProjection::GaussNewton : EquilibriumProjection::None;
  lq.P = cfg.dt * cfg.contact_r1 * MatX::Identity(1, 1);
  lq.R = cfg.dt * cfg.contact_r2 * MatX::Identity(3, 3);
  lq.Qf = cfg.contact_qf * MatX::Identity(6, 6);
  lq.discretisation = cfg.contact_discretisation;
  lq.u_ref_at_equilibrium = cfg.contact_torque_reference == TorqueReference::Equilibrium;
  lq.lambda_ref = VecX::Constant(1, cfg.lambda_ref.value_or(0));
  const auto design = design_constrained_lq(chain, surface, Vec<3>(cfg.theta0), Vec<1>::Constant(cfg.lambda0), lq);
  const ConstrainedLqController<3, 1> contact(design);
  Vec<6> x0;
  x0 << cfg.theta_start, cfg.thetadot_start;
  IlqrSettings is;
  is.mode = cfg.free_mode;
  is.max_iterations = cfg.free_max_iterations;
  Ilqr<3> solver(EulerChainModel<3>(chain),
                 QuadraticCost<6, 3>::terminal_and_effort(design.linearisation.x0, cfg.free_r, cfg.free_qf), cfg.dt,
                 k_contact, is);
  const FeedbackPolicy<6, 3> free(solver.solve(x0));
  auto policy =
      make_switched<3>([&](const Vec<6>& x, Scalar, int k) { return free.feedback(x, k); },
                       [&](const Vec<6>& x, Scalar, int k) { return contact.compute(x, k - k_switch); }, k_switch);
  SimSettings s;
  s.dt = cfg.dt;
  s.substeps = cfg.substeps;
  s.t_final = cfg.t_final;
  s.restitution = cfg.restitution;
  s.contact_model = cfg.contact_model;
  const HybridSimulator<3, 1> sim(chain, surface, s);
  HybridSimulator<3, 1>::TrajectoryT tr;
  sim.prepare(tr);
  sim.run(x0, policy, tr);
  const double ns = median_ns_per_call(
      [&] {
        sim.run(x0, policy, tr);
        do_not_optimize(tr.samples.back().theta[0]);
      },
      11);
  print_row("tapping, task laws (iLQR, eq. 24)", s, static_cast<int>(tr.events.size()), ns);
}


// The PD press of `scenario` returning its torque as a plain vector (no Command: for Dynamic sizes a Command's
// run-time-sized torque would allocate in the policy, which is not the simulator's cost).
template <int N>
struct PdPressVector {
  Vec<N> theta0, u0;
  int k_switch;
  template <class X>
  JointVec<N> operator()(const X& x, double, int k) const {
    JointVec<N> tau = 0.05 * (theta0 - x.head(theta0.size())) - 0.004 * x.tail(theta0.size());
    if (k >= k_switch) tau += u0;
    return tau;
  }
};

template <int N, int M>
struct TappingRun {
  HybridSimulator<N, M> sim;
  PdPressVector<N> policy;
  Vec<state_dim(N)> x0;
  typename HybridSimulator<N, M>::TrajectoryT tr;
  explicit TappingRun(const SimSettings& s)
      : sim(Chain<N>(ChainParams::paper()), Constraint<M>::paper_surface(), s), x0(6) {
    Vec<N> theta0(3), start(3);
    theta0 << 60 * kDeg, 30 * kDeg, std::acos(-0.6) - 90 * kDeg;
    start << 78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg;
    policy = {theta0,
              constraint_jacobian(sim.chain(), sim.surface(), theta0).transpose() * Vec<M>::Constant(1, 0.1), 350};
    x0 << start, Vec<N>::Zero(3);
    sim.prepare(tr);
    sim.run(x0, policy, tr);
  }
  double ms() {
    const auto t0 = std::chrono::steady_clock::now();
    sim.run(x0, policy, tr);
    do_not_optimize(tr.samples.back().theta[0]);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3;
  }
};

void dynamic_against_fixed(int runs) {
  std::printf("| tapping (0.6 s, 10 substeps) | events | HybridSimulator<3, 1> [ms] | HybridSimulator<Dynamic, Dynamic> [ms] "
              "| Dynamic / fixed |\n|---|---|---|---|---|\n");
  for (ContactModel model : {ContactModel::Bilateral, ContactModel::Unilateral}) {
    SimSettings s;
    s.contact_model = model;
    TappingRun<3, 1> fixed(s);
    TappingRun<Dynamic, Dynamic> dynamic(s);
    std::vector<double> tf, td;
    for (int r = 0; r < runs; ++r) {
      tf.push_back(fixed.ms());
      td.push_back(dynamic.ms());
    }
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    const double mf = median(tf), md = median(td);
    std::printf("| %s | %zu / %zu | %.3f | %.3f | %.2fx |\n", model == ContactModel::Bilateral ? "bilateral" : "unilateral",
                fixed.tr.events.size(), dynamic.tr.events.size(), mf, md, md / mf);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if ((argc == 2 || argc == 3) && std::strcmp(argv[1], "--dynamic") == 0) {
    dynamic_against_fixed(argc == 3 ? std::atoi(argv[2]) : 31);
    return 0;
  }
  const auto paper = Constraint<1>::paper_surface();
  const auto far = Constraint<1>::line(Vec2(1, 0), 1.0);  // out of reach: free motion only
  std::printf("| scenario (0.6 s, dt = 1 ms)        | substeps | events | run [ms] | steps/s     | ns/substep |\n");
  std::printf("|---|---|---|---|---|---|\n");
  SimSettings s;
  scenario<3, 1>("free only, n=3 (fixed)", far, s, false);
  scenario<3, 1>("contact only, n=3 (fixed)", paper, s, true);
  scenario<3, 1>("tapping (free, impact, contact)", paper, s, false);
  task_laws_scenario();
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
