#pragma once
// run_task's stages with the actuator lag (lagged_task.hpp): defined here, instantiated once per size in
// lagged_task_3.cpp and lagged_task_dynamic.cpp. Two units rather than one, so that the two sizes compile side by
// side: the sanitizer build (header-only, under ASan) spent most of its stage on the one unit holding both.
#include "lagged_task.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <vector>

#include "contact_design_stage.hpp"
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_ilqr.hpp"
#include "finger_lq/control/lagged_penalty.hpp"
#include "finger_lq/sim/delayed_policy.hpp"
#include "finger_lq/sim/lagged_policy.hpp"
#include "free_phase_stage.hpp"
#include "simulation_stage.hpp"
#include "summary_stage.hpp"

namespace finger_lq::detail {

namespace {

using Clock = std::chrono::steady_clock;
double lag_seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

//! The lagged contact design of Theorem 2 at (theta0, 0, tau0, lambda0) with the task's weights (the chain's,
//! padded to z: control/lagged_contact_design.hpp) and the actuator at rest at t_final (LaggedTerminalWeights::
//! at_rest(): the torque and the last period's force weighted at the end; docs/actuator_lag.md, "Rest at t_final").
template <int N>
LaggedConstrainedLqDesign<N, 1> design_lagged_contact(const TaskSetting<N>& s, StageReporter& report,
                                                      TaskSummary& sum) {
  report("contact design", 0);
  const TaskConfig& cfg = s.cfg;
  ConstrainedLqSettings lq = contact_lq_settings(s, 1, contact_horizon_start(s));
  if (cfg.lambda_ref) lq.lambda_ref = VecX::Constant(1, *cfg.lambda_ref);
  const Vec<N> theta0 = cfg.theta0;
  ActuatorParams lag = ActuatorParams::lag(cfg.actuator_time_constant);  // the designs do not model the delay
  auto design = report.as_input_error(
      "task: no contact controller (Theorem 2) for this finger (model.*) with the actuator lag "
      "(actuator.time_constant), posture (contact_phase.theta0_deg) and weights (contact_phase.r1, r2, qf): ",
      [&] {
        return design_lagged_constrained_lq(s.chain, s.surface, theta0, Vec<1>(cfg.lambda0), lag, lq,
                                            LaggedTerminalWeights::at_rest());
      });
  record_contact_design(design, cfg, s.n, sum, design.linearisation.base.projected);
  sum.theta0_phi = design.linearisation.base.phi[0];
  return design;
}

//! Eq. 53 on z = (theta, thetadot, tau): the terminal weights of the chain's state as without the lag, none on the
//! torque (the contact law takes the torque from wherever the swing leaves it); the start torque is the one held
//! at rest (gravity at the start posture), as the simulated actuator's.
template <int N>
FeedbackPolicy<lagged_state_dim(N), N> plan_lagged_free_phase(const TaskSetting<N>& s,
                                                              const Vec<lagged_state_dim(N)>& z_target,
                                                              const Vec<N>& tau_start, StageReporter& report,
                                                              TaskResult& res) {
  constexpr int Z = lagged_state_dim(N);
  report("free-phase iLQR", 0.05);
  const TaskConfig& cfg = s.cfg;
  const int n = s.n;
  const DesignWeights w = cfg.design_weights();
  QuadraticCost<Z, N> cost;
  cost.Q = Mat<Z, Z>::Zero(3 * n, 3 * n);
  cost.R = w.free_r * Mat<N, N>::Identity(n, n);
  cost.Qf = Mat<Z, Z>::Zero(3 * n, 3 * n);
  cost.Qf.topLeftCorner(n, n) = w.free_qf_angle * Mat<N, N>::Identity(n, n);
  cost.Qf.block(n, n, n, n) = w.free_qf_rate * Mat<N, N>::Identity(n, n);
  cost.x_target = z_target;
  cost.x_ref = Vec<Z>::Zero(3 * n);
  cost.u_ref = Vec<N>::Zero(n);
  IlqrSettings settings;
  settings.mode = cfg.free_mode;
  settings.max_iterations = cfg.free_max_iterations;
  using Model = LaggedChainModel<N>;
  IlqrSolver<Model> solver(Model(s.chain, ActuatorParams::lag(cfg.actuator_time_constant)), cost, cfg.dt,
                           s.k_contact, settings);
  const SurfaceClearance<N, 1> clearance(s.chain, s.surface, cfg.free_clearance, cfg.dt, s.k_contact);
  const LandingSpeed<N, 1> landing(s.chain, s.surface, cfg.free_landing);
  const LaggedStatePenalty<N> lagged_clearance(clearance, n), lagged_landing(landing, n);
  const PenaltySum<Z> both(&lagged_clearance, &lagged_landing);
  set_free_penalty(solver, cfg, &lagged_clearance, &lagged_landing, &both);
  solver.set_iteration_observer([&](int iteration, Scalar) {
    report("free-phase iLQR", 0.05 + 0.5 * iteration / std::max(1, cfg.free_max_iterations));
  });
  Vec<Z> z_start(3 * n);
  z_start << s.x_start(), tau_start;
  const bool lagrangian =
      cfg.free_clearance.enabled() && cfg.free_clearance_method == ClearanceMethod::AugmentedLagrangian;
  FreePhaseOuter outer;
  const auto& plan = report.as_input_error(
      "task: no free-phase plan (Theorem 1) for this finger (model.*) with the actuator lag (actuator.time_constant), "
      "start (start.*) and weights (free_phase.*): ",
      [&]() -> const IlqrResult<Z, N>& {
        if (lagrangian) return solve_free_with_lagrangian(solver, s, z_start, &lagged_landing, outer);
        return solver.solve(z_start);
      });
  record_free_plan(s, plan, res, lagrangian ? &outer : nullptr);
  return FeedbackPolicy<Z, N>(plan);
}

//! The tap with controller -> delay (actuator.delay) -> lag -> joints; `commands` receives the command reaching
//! the actuator at each step (steps + 1 entries).
template <int N>
Trajectory<N, 1> simulate_lagged_tap(const TaskSetting<N>& s, const FeedbackPolicy<lagged_state_dim(N), N>& free_policy,
                                     const LaggedConstrainedLqController<N, 1>& controller, int k_start,
                                     const Vec<N>& tau_start, StageReporter& report, std::vector<Vec<N>>& commands) {
  constexpr int Z = lagged_state_dim(N);
  report("simulation", 0.6);
  const TaskConfig& cfg = s.cfg;
  const HybridSimulator<N, 1> sim(s.chain, s.real_surface, tap_sim_settings(cfg));
  const auto report_step = simulation_progress(report, s.steps);
  auto policy = make_switched<N>(
      [&](const Vec<Z>& z, Scalar, int k) {
        report_step(k);
        return free_policy.feedback(z, k);
      },
      [&](const Vec<Z>& z, Scalar, int k) {
        report_step(k);
        return controller.compute(z, k - k_start);
      },
      s.k_switch, static_cast<int>(ControllerId::FreeIlqr), static_cast<int>(ControllerId::ContactLq));
  Trajectory<N, 1> traj;
  sim.prepare(traj);
  const Scalar T = cfg.actuator_time_constant;
  const int d = cfg.actuator().delay_steps;
  if (d == 0) {
    auto lagged = make_lagged<N>([&policy](const Vec<Z>& z, Scalar t, int k) { return policy(z, t, k); }, T, cfg.dt,
                                 tau_start, &commands);
    sim.run(s.x_start(), lagged, traj);
    return traj;
  }
  // The delayed command of step k is the controller's of k - d; before the first arrives, the torque held at rest.
  auto delayed = make_delayed<N>([&policy](const Vec<Z>& z, Scalar t, int k) { return policy(z, t, k); }, d,
                                 tau_start, static_cast<int>(ControllerId::FreeIlqr));
  auto lagged = make_lagged<N>([&delayed](const Vec<Z>& z, Scalar t, int k) { return delayed(z, t, k); }, T, cfg.dt,
                               tau_start, &commands);
  sim.run(s.x_start(), lagged, traj);
  return traj;
}

//! Appends the command columns u%d_Nm to the series: the command of each row's control step (the last grid
//! instant, which no controller call follows, keeps the previous step's).
template <int N>
void append_commands(int n, std::vector<Vec<N>>& commands, TaskResult& res) {
  for (std::size_t k = 1; k < commands.size(); ++k)
    if (!commands[k].allFinite()) commands[k] = commands[k - 1];
  const Eigen::Index cols = res.series.cols(), rows = res.series.rows();
  Eigen::Index step_col = 0;
  for (std::size_t c = 0; c < res.columns.size(); ++c)
    if (res.columns[c] == "step") step_col = static_cast<Eigen::Index>(c);
  for (int i = 0; i < n; ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "u%d_Nm", i + 1);
    res.columns.push_back(buf);
  }
  res.series.conservativeResize(rows, cols + n);
  const int last = static_cast<int>(commands.size()) - 1;
  for (Eigen::Index r = 0; r < rows; ++r) {
    const int k = std::min(std::max(static_cast<int>(res.series(r, step_col)), 0), last);
    res.series.row(r).tail(n) = commands[static_cast<std::size_t>(k)].transpose();
  }
}

}  // namespace

template <int N>
void run_lagged_task(const TaskSetting<N>& s, StageReporter& report, TaskResult& res) {
  TaskSummary& sum = res.summary;
  const TaskConfig& cfg = s.cfg;
  auto t0 = Clock::now();
  const LaggedConstrainedLqDesign<N, 1> design = design_lagged_contact(s, report, sum);
  const LaggedConstrainedLqController<N, 1> controller(design);
  sum.time_design_s = lag_seconds_since(t0);

  const Vec<N> tau_start = s.chain.gravity(Vec<N>(cfg.theta_start));  // held at rest before the first command
  t0 = Clock::now();
  const auto free_policy = plan_lagged_free_phase(s, design.linearisation.x0, tau_start, report, res);
  sum.time_ilqr_s = lag_seconds_since(t0);

  t0 = Clock::now();
  std::vector<Vec<N>> commands(static_cast<std::size_t>(s.steps) + 1,
                               Vec<N>::Constant(s.n, std::numeric_limits<Scalar>::quiet_NaN()));
  const Trajectory<N, 1> traj =
      simulate_lagged_tap(s, free_policy, controller, contact_horizon_start(s), tau_start, report, commands);
  sum.time_simulation_s = lag_seconds_since(t0);

  report("summary", 0.95);
  summarise(s, traj, res);
  append_commands<N>(s.n, commands, res);
}

}  // namespace finger_lq::detail
