#pragma once
// The stages of run_task for one compile-time size (3 or Dynamic): each size is instantiated once,
// in run_task_3.cpp and run_task_dynamic.cpp.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/quadratic_cost.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"
#include "finger_lq/task.hpp"

namespace finger_lq {

namespace detail {

inline std::vector<std::string> series_columns(int n) {
  std::vector<std::string> c = {"t_s", "step", "phase", "controller"};
  for (const char* name : {"theta%d_rad", "thetadot%d_rad_s", "tau%d_Nm"})
    for (int i = 1; i <= n; ++i) {
      char buf[32];
      std::snprintf(buf, sizeof buf, name, i);
      c.push_back(buf);
    }
  for (const char* name :
       {"lambda_N", "tip_x_m", "tip_y_m", "phi_m", "phidot_m_s", "force_x_N", "force_y_N", "pulling"})
    c.push_back(name);
  return c;
}

inline std::vector<std::string> trace_columns() {
  return {"iteration",     "cost",           "cost_change",   "expected_change",
          "step",          "regularisation", "gradient_norm", "relative_gradient",
          "derivatives_s", "backward_s",     "forward_s"};
}

template <int N>
TaskResult run_task_fixed(const TaskConfig& cfg, const TaskProgress& progress) {
  using clock = std::chrono::steady_clock;
  const auto seconds_since = [](clock::time_point t0) {
    return std::chrono::duration<double>(clock::now() - t0).count();
  };
  const auto t_start = clock::now();
  const auto report = [&](const char* stage, double f) {
    if (progress) progress(stage, f);
  };
  TaskResult res;
  res.config = cfg;
  TaskSummary& sum = res.summary;
  const int n = cfg.dof();
  const Chain<N> chain(cfg.chain);
  const auto surface = Constraint<1>::line(cfg.surface_normal, cfg.surface_offset);  // the modelled surface
  // The surface the simulated fingertip meets: the modelled one shifted by surface_shift along its normal.
  const auto real_surface =
      Constraint<1>::line(cfg.surface_normal, cfg.surface_offset + cfg.surface_shift * cfg.surface_normal.norm());
  const int k_contact = cfg.step_of(cfg.t_contact), k_switch = cfg.step_of(cfg.t_switch), K = cfg.steps_total();

  // 1. Contact design (Theorem 2).
  report("contact design", 0);
  auto t0 = clock::now();
  const int k_design_start = cfg.contact_horizon == ContactHorizon::SwitchToEnd ? k_switch : k_contact;
  ConstrainedLqSettings lq = ConstrainedLqSettings::paper(n, 1, cfg.dt, K - k_design_start);
  lq.linearisation.projection = cfg.project_theta0 ? EquilibriumProjection::GaussNewton : EquilibriumProjection::None;
  lq.P = cfg.dt * cfg.contact_r1 * MatX::Identity(1, 1);
  lq.R = cfg.dt * cfg.contact_r2 * MatX::Identity(n, n);
  lq.Qf = cfg.contact_qf * MatX::Identity(2 * n, 2 * n);
  if (cfg.lambda_ref) lq.lambda_ref = VecX::Constant(1, *cfg.lambda_ref);
  const Vec<N> theta0 = cfg.theta0;
  // A valid config the design cannot serve is the user's input, not an engine fault: say which keys
  // it comes from (the engine's own message names only its internal quantities).
  const auto design = [&] {
    try {
      return design_constrained_lq(chain, surface, theta0, Vec<1>(cfg.lambda0), lq);
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      throw InvalidArgument(std::string("task: no contact controller (Theorem 2) for this finger (model.*), posture "
                                        "(contact_phase.theta0_deg) and weights (contact_phase.r1, r2, qf): ") +
                            e.what());
    }
  }();
  const ConstrainedLqController<N, 1> contact_controller(design);
  sum.theta0_used = design.linearisation.x0.head(n);
  sum.theta0_source = design.linearisation.projected ? "projected onto Phi = 0" : "as given";
  sum.theta0_phi = design.linearisation.phi[0];
  sum.reduced_dim = design.reduced_dim();
  sum.contact_horizon_steps = design.horizon();
  sum.time_design_s = seconds_since(t0);

  // 2. Free phase (Theorem 1, eq. 53) towards the equilibrium the contact controller uses.
  report("free-phase iLQR", 0.05);
  t0 = clock::now();
  using Model = EulerChainModel<N>;
  const Model model(chain);
  const Vec<state_dim(N)> x_target = design.linearisation.x0;
  const auto cost = QuadraticCost<state_dim(N), N>::terminal_and_effort(x_target, cfg.free_r, cfg.free_qf);
  IlqrSettings is;
  is.mode = cfg.free_mode;
  is.max_iterations = cfg.free_max_iterations;
  IlqrSolver<Model> solver(model, cost, cfg.dt, k_contact, is);
  const SurfaceClearance<N, 1> clearance(chain, surface, cfg.free_clearance, cfg.dt, k_contact);
  if (cfg.free_clearance.enabled()) solver.set_running_penalty(&clearance);
  // Each iteration reports progress, so that a caller can stop a long solve there (Python's Ctrl-C):
  // what the report throws leaves run_task unchanged, not wrapped as a bad-input error below.
  std::exception_ptr stopped_by_report;
  solver.set_iteration_observer([&](int iteration, Scalar) {
    try {
      report("free-phase iLQR", 0.05 + 0.5 * iteration / std::max(1, cfg.free_max_iterations));
    } catch (...) {
      stopped_by_report = std::current_exception();
      throw;
    }
  });
  Vec<state_dim(N)> x_start(2 * n);
  x_start << cfg.theta_start, cfg.thetadot_start;
  const auto& plan = [&]() -> const IlqrResult<state_dim(N), N>& {
    try {
      return solver.solve(x_start);
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      if (stopped_by_report) std::rethrow_exception(stopped_by_report);
      throw InvalidArgument(std::string("task: no free-phase plan (Theorem 1) for this finger (model.*), start "
                                        "(start.*) and weights (free_phase.*): ") +
                            e.what());
    }
  }();
  sum.ilqr_status = to_string(plan.status);
  sum.ilqr_converged = plan.converged();
  sum.ilqr_iterations = plan.iterations;
  sum.ilqr_cost = plan.cost;
  sum.ilqr_relative_gradient = plan.relative_gradient;
  sum.plan_max_phi = -std::numeric_limits<Scalar>::infinity();
  for (int k = 0; k < k_contact; ++k)
    sum.plan_max_phi = std::max(sum.plan_max_phi, surface.value(chain.fingertip(plan.x[k].head(n)))[0]);
  res.ilqr_cost_history = plan.cost_history;
  res.trace_columns = trace_columns();
  res.ilqr_trace.resize(static_cast<Eigen::Index>(plan.trace.size()),
                        static_cast<Eigen::Index>(res.trace_columns.size()));
  for (std::size_t i = 0; i < plan.trace.size(); ++i) {
    const auto& it = plan.trace[i];
    res.ilqr_trace.row(static_cast<Eigen::Index>(i)) << it.iteration, it.cost, it.cost_change, it.expected_change,
        it.step, it.regularization, it.gradient_norm, it.relative_gradient, it.derivatives_s, it.backward_s,
        it.forward_s;
  }
  const FeedbackPolicy<state_dim(N), N> free_policy(plan);
  sum.time_ilqr_s = seconds_since(t0);

  // 3. Hybrid simulation with the switch before contact.
  report("simulation", 0.6);
  t0 = clock::now();
  SimSettings ss;
  ss.dt = cfg.dt;
  ss.substeps = cfg.substeps;
  ss.t_final = cfg.t_final;
  ss.restitution = cfg.restitution;
  ss.contact_model = cfg.contact_model;
  const HybridSimulator<N, 1> sim(chain, real_surface, ss);
  // A long simulation reports every 1000 steps too (a caller may stop it there), whichever law runs.
  const auto report_step = [&](int k) {
    if (k > 0 && k % 1000 == 0) report("simulation", 0.6 + 0.35 * k / K);
  };
  auto policy = make_switched<N>(
      [&](const Vec<state_dim(N)>& x, Scalar, int k) {
        report_step(k);
        return free_policy.feedback(x, k);
      },
      [&](const Vec<state_dim(N)>& x, Scalar, int k) {
        report_step(k);
        return contact_controller.compute(x, k - k_design_start);
      },
      k_switch, static_cast<int>(ControllerId::FreeIlqr), static_cast<int>(ControllerId::ContactLq));
  Trajectory<N, 1> traj;
  sim.prepare(traj);
  sim.run(x_start, policy, traj);
  sum.sim_status = to_string(traj.status);
  sum.time_simulation_s = seconds_since(t0);

  // 4. Series and summary.
  report("summary", 0.95);
  res.columns = series_columns(n);
  const auto rows = traj.time_ordered();
  res.series.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(res.columns.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const auto& s = rows[r];
    auto row = res.series.row(static_cast<Eigen::Index>(r));
    Eigen::Index c = 0;
    row(c++) = s.t;
    row(c++) = s.step;
    row(c++) = static_cast<int>(s.phase);
    row(c++) = s.controller;
    for (int i = 0; i < n; ++i) row(c++) = s.theta[i];
    for (int i = 0; i < n; ++i) row(c++) = s.thetadot[i];
    for (int i = 0; i < n; ++i) row(c++) = s.tau[i];
    row(c++) = s.lambda[0];
    row(c++) = s.tip.x();
    row(c++) = s.tip.y();
    row(c++) = s.phi[0];
    row(c++) = s.phidot[0];
    row(c++) = s.force.x();
    row(c++) = s.force.y();
    row(c++) = s.pulling ? 1 : 0;
  }
  sum.contact_time = traj.contact_time();
  sum.impact_impulse = traj.impact_impulse();
  if (const auto* e = traj.first(EventKind::Touchdown)) sum.approach_velocity = e->phidot_before[0];
  sum.pulling_samples = traj.pulling_samples;
  sum.first_pull_time = traj.first_pull_time;
  if (traj.status == SimStatus::Ok) {
    const auto& last = traj.samples.back();
    sum.final_posture_error_deg = (last.theta - theta0).cwiseAbs().maxCoeff() * 180 / M_PI;
    if (last.phase == Phase::Contact) sum.final_lambda = last.lambda[0];
    Scalar peak = -std::numeric_limits<Scalar>::infinity();
    for (const auto& s : traj.samples)
      if (s.phase == Phase::Contact) peak = std::max(peak, s.lambda[0]);
    if (std::isfinite(peak)) sum.peak_lambda = peak;
    if (k_switch >= 1 && k_switch <= K)
      sum.torque_jump_at_switch = (traj.samples[static_cast<std::size_t>(k_switch)].tau -
                                   traj.samples[static_cast<std::size_t>(k_switch - 1)].tau)
                                      .norm();
    // Rise time: first grid time after contact at which lambda reaches 10 % and 90 % of its final value.
    if (std::isfinite(sum.final_lambda) && sum.final_lambda > 0) {
      Scalar t10 = TaskSummary::nan, t90 = TaskSummary::nan;
      for (const auto& s : traj.samples) {
        if (s.phase != Phase::Contact) continue;
        if (std::isnan(t10) && s.lambda[0] >= 0.1 * sum.final_lambda) t10 = s.t;
        if (std::isnan(t90) && s.lambda[0] >= 0.9 * sum.final_lambda) t90 = s.t;
      }
      sum.lambda_rise_time = t90 - t10;
    }
  }
  sum.time_total_s = seconds_since(t_start);
  report("done", 1);
  return res;
}

}  // namespace detail

extern template TaskResult detail::run_task_fixed<3>(const TaskConfig&, const TaskProgress&);
extern template TaskResult detail::run_task_fixed<Dynamic>(const TaskConfig&, const TaskProgress&);

}  // namespace finger_lq
