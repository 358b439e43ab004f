#pragma once
// run_task with friction (surface.friction > 0, issue 19): the contact design for the point contact (Theorem 2,
// m = 2, the force-vector reference), the paper's free-phase plan, the friction simulation and the summary.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "delayed_run.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/point_contact_design.hpp"
#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/friction_simulator.hpp"
#include "contact_design_stage.hpp"
#include "free_phase_stage.hpp"
#include "series_table.hpp"
#include "summary_stage.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! The series' extra columns with friction, after series_columns(): the tangential force and the mode.
inline std::vector<std::string> friction_columns() { return {"lambda_t_N", "contact_mode"}; }

//! The sample as the frictionless series writes it (lambda = lambda_n, phase contact for stick and slip).
template <int N>
Sample<N, 1> as_line_sample(const FrictionSample<N>& f, const Vec2& normal) {
  Sample<N, 1> s;
  s.t = f.t;
  s.step = f.step;
  s.phase = f.mode == ContactMode::Free ? Phase::Free : Phase::Contact;
  s.controller = f.controller;
  s.pulling = f.pulling;
  s.theta = f.theta;
  s.thetadot = f.thetadot;
  s.tau = f.tau;
  s.lambda = Vec<1>(f.lambda[0]);
  s.tip = f.tip;
  s.tip_velocity = f.tip_velocity;
  s.phi = Vec<1>(f.phi);
  s.phidot = Vec<1>(normal.dot(f.tip_velocity));
  s.force = f.force;
  return s;
}

template <int N>
void run_friction_task(const TaskSetting<N>& s, StageReporter& report, TaskResult& res) {
  using clock = std::chrono::steady_clock;
  const auto seconds_since = [](clock::time_point t0) {
    return std::chrono::duration<double>(clock::now() - t0).count();
  };
  const TaskConfig& cfg = s.cfg;
  TaskSummary& sum = res.summary;
  // ---- contact design: Theorem 2 for the fingertip held where theta0 puts it, about the force vector
  auto t0 = clock::now();
  report("contact design", 0);
  const int k_start = contact_horizon_start(s);
  ConstrainedLqSettings lq = contact_lq_settings(s, 2, k_start);  // r1 on each component of the force vector
  const Vec2 f0(cfg.lambda0 * std::cos(cfg.force_angle), cfg.lambda0 * std::sin(cfg.force_angle));
  lq.lambda_ref = cfg.lambda_ref ? VecX(cfg.force_target()) : VecX(VecX::Zero(2));
  const Vec<N> theta0 = cfg.theta0;
  const auto design = report.as_input_error(
      "task: no contact controller (Theorem 2, point contact) for this finger (model.*), posture "
      "(contact_phase.theta0_deg) and weights (contact_phase.r1, r2, qf): ",
      [&] { return design_point_contact_lq(s.chain, cfg.surface_normal, theta0, f0, lq); });
  record_contact_design(design, cfg, s.n, sum, design.linearisation.projected);
  sum.theta0_phi = s.surface.value(s.chain.fingertip(Vec<N>(sum.theta0_used)))[0];
  const ConstrainedLqController<N, 2> controller(design);
  sum.time_design_s = seconds_since(t0);

  // ---- free phase: the paper's plan to theta0 (it does not see the friction)
  t0 = clock::now();
  const auto free_policy = plan_free_phase(s, Vec<state_dim(N)>(design.linearisation.x0), report, res);
  sum.time_ilqr_s = seconds_since(t0);

  // ---- simulation on the real surface with friction
  t0 = clock::now();
  report("simulation", 0.6);
  SimSettings ss;
  ss.dt = cfg.dt;
  ss.substeps = cfg.substeps;
  ss.t_final = cfg.t_final;
  ss.contact_model = cfg.contact_model;  // restitution stays 0: the friction simulator's impacts are plastic
  const FrictionSimulator<N> sim(s.chain, s.real_surface, cfg.friction, ss);
  auto policy = make_switched<N>(
      [&](const Vec<state_dim(N)>& x, Scalar, int k) { return free_policy.feedback(x, k); },
      [&](const Vec<state_dim(N)>& x, Scalar, int k) { return controller.compute(x, k - k_start); }, s.k_switch,
      static_cast<int>(ControllerId::FreeIlqr), static_cast<int>(ControllerId::ContactLq));
  FrictionTrajectory<N> traj;
  sim.prepare(traj);
  run_with_delay(s, sim, policy, traj);
  sum.time_simulation_s = seconds_since(t0);

  // ---- summary: the frictionless series' columns (lambda = lambda_n), then lambda_t and the mode
  report("summary", 0.95);
  sum.sim_status = traj.status;
  res.columns = series_columns<N>(s.n);
  const auto extra = friction_columns();
  res.columns.insert(res.columns.end(), extra.begin(), extra.end());
  const int rows = traj.status == SimStatus::Ok ? s.steps + 1 : traj.steps_completed + 1;
  res.series.resize(rows, static_cast<Eigen::Index>(res.columns.size()));
  const Eigen::Index base = static_cast<Eigen::Index>(res.columns.size() - extra.size());
  const Vec2 normal = sim.normal();
  for (int r = 0; r < rows; ++r) {
    const auto& f = traj.samples[static_cast<std::size_t>(r)];
    auto row = res.series.row(r);
    fill_series_row(as_line_sample(f, normal), s.n, row);
    row(base) = f.lambda[1];
    row(base + 1) = static_cast<Scalar>(static_cast<int>(f.mode));  // 0 free, 1 stick, 2 slip
  }
  for (const auto& e : traj.events) {
    if (e.kind == FrictionEventKind::Touchdown && std::isnan(sum.contact_time)) {
      sum.contact_time = e.t;
      sum.impact_impulse = e.impulse[0];
      sum.approach_velocity = normal.dot(s.chain.jacobian(Vec<N>(e.theta)) * Vec<N>(e.thetadot_before));
    }
  }
  sum.slip_events = 0;
  for (const auto& e : traj.events)
    sum.slip_events +=
        e.kind == FrictionEventKind::Slip || (e.kind == FrictionEventKind::Touchdown && e.after == ContactMode::Slip);
  sum.stick_events = traj.count(FrictionEventKind::Stick);
  sum.liftoff_events = traj.count(FrictionEventKind::Liftoff);
  sum.pulling_samples = 0;
  Scalar peak = -std::numeric_limits<Scalar>::infinity(), ratio = 0;
  bool any_contact = false;
  for (int r = 0; r < rows; ++r) {
    const auto& f = traj.samples[static_cast<std::size_t>(r)];
    if (f.mode == ContactMode::Free) continue;
    any_contact = true;
    peak = std::max(peak, f.lambda[0]);
    ratio = std::max(ratio, cone_ratio(f.lambda, cfg.friction));
    if (f.pulling) {
      if (sum.pulling_samples == 0) sum.first_pull_time = f.t;
      ++sum.pulling_samples;
    }
  }
  if (any_contact) sum.max_cone_ratio = ratio;
  if (traj.status != SimStatus::Ok) return;
  if (std::isfinite(peak)) sum.peak_lambda = peak;
  const auto& last = traj.samples.back();
  sum.final_posture_error_deg = (last.theta - theta0).cwiseAbs().maxCoeff() * 180 / M_PI;
  if (last.mode != ContactMode::Free) {
    sum.final_lambda = last.lambda[0];
    sum.final_force = last.lambda;
    sum.force_direction_error_deg = std::abs(force_direction(last.lambda) - cfg.force_angle) * 180 / M_PI;
    sum.force_magnitude_error = std::abs(last.lambda.norm() - cfg.lambda_target());
  }
  record_switch_and_rise(s, traj.samples, [](const auto& f) { return f.mode != ContactMode::Free; }, sum);
}

}  // namespace finger_lq::detail
