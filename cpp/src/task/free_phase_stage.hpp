#pragma once
// run_task's second stage: the free-phase plan of Theorem 1 (eq. 53) towards the contact equilibrium.
#include <algorithm>
#include <limits>

#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/landing_speed.hpp"
#include "finger_lq/control/quadratic_cost.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "series_table.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! The sum of the free phase's running penalties that are on (the solver takes one).
template <int NX>
class PenaltySum final : public RunningPenalty<NX> {
 public:
  PenaltySum(const RunningPenalty<NX>* a, const RunningPenalty<NX>* b) : a_(a), b_(b) {}
  Scalar value(const Vec<NX>& x, int k) const override { return a_->value(x, k) + b_->value(x, k); }
  void accumulate(const Vec<NX>& x, int k, Scalar scale, Vec<NX>& g, Mat<NX, NX>& H) const override {
    a_->accumulate(x, k, scale, g, H);
    b_->accumulate(x, k, scale, g, H);
  }

 private:
  const RunningPenalty<NX>* a_;
  const RunningPenalty<NX>* b_;
};

//! The summary's free-phase fields, the iLQR trace and its cost history from the plan (of x, or of z with the
//! actuator lag: theta leads both).
template <int N, int NX, int NU>
void record_free_plan(const TaskSetting<N>& s, const IlqrResult<NX, NU>& plan, TaskResult& res) {
  TaskSummary& sum = res.summary;
  sum.ilqr_status = plan.status;
  sum.ilqr_iterations = plan.iterations;
  sum.ilqr_cost = plan.cost;
  sum.ilqr_relative_gradient = plan.relative_gradient;
  sum.plan_max_phi = -std::numeric_limits<Scalar>::infinity();
  for (int k = 0; k < s.k_contact; ++k)
    sum.plan_max_phi = std::max(sum.plan_max_phi, s.surface.value(s.chain.fingertip(plan.x[k].head(s.n)))[0]);
  res.ilqr_cost_history = plan.cost_history;
  res.trace_columns = trace_columns();
  res.ilqr_trace.resize(static_cast<Eigen::Index>(plan.trace.size()),
                        static_cast<Eigen::Index>(std::size(kTraceTable)));
  for (std::size_t i = 0; i < plan.trace.size(); ++i)
    for (std::size_t c = 0; c < std::size(kTraceTable); ++c)
      res.ilqr_trace(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c)) = kTraceTable[c].value(plan.trace[i]);
}

//! Gives the free-phase iLQR the running penalty the task asks for: the surface clearance, the landing speed, both
//! (their sum) or none. The one choice for the paper's state x and the lagged z (lagged_task_stages.hpp).
template <class Solver, int Z>
void set_free_penalty(Solver& solver, const TaskConfig& cfg, const RunningPenalty<Z>* clearance,
                      const RunningPenalty<Z>* landing, const RunningPenalty<Z>* both) {
  if (cfg.free_clearance.enabled() && cfg.free_landing.enabled())
    solver.set_running_penalty(both);
  else if (cfg.free_clearance.enabled())
    solver.set_running_penalty(clearance);
  else if (cfg.free_landing.enabled())
    solver.set_running_penalty(landing);
}

//! Eq. 53 with the weights scaled to this finger (design.weights; exactly eq. 53's for the paper's finger).
template <int N>
QuadraticCost<state_dim(N), N> free_phase_cost(const TaskSetting<N>& s, const Vec<state_dim(N)>& x_target) {
  const DesignWeights w = s.cfg.design_weights();
  auto cost = QuadraticCost<state_dim(N), N>::terminal_and_effort(x_target, w.free_r, w.free_qf_angle);
  cost.Qf.bottomRightCorner(s.n, s.n) = w.free_qf_rate * Mat<N, N>::Identity(s.n, s.n);
  return cost;
}

inline IlqrSettings free_phase_settings(const TaskConfig& cfg) {
  IlqrSettings settings;
  settings.mode = cfg.free_mode;
  settings.max_iterations = cfg.free_max_iterations;
  return settings;
}

//! The free phase's problem: t_contact / dt explicit-Euler steps towards x_target (the contact design's equilibrium
//! state), with the surface-clearance penalty and the soft-landing term if the config enables them. The solver and
//! the penalties it points to live together (not copyable), so that the re-planning of the free phase
//! (free_phase_mpc.hpp) can keep solving the plan's problem during the simulation.
template <int N>
struct FreePhaseProblem {
  using Model = EulerChainModel<N>;
  FreePhaseProblem(const TaskSetting<N>& s, const Vec<state_dim(N)>& x_target)
      : solver(Model(s.chain), free_phase_cost(s, x_target), s.cfg.dt, s.k_contact, free_phase_settings(s.cfg)),
        clearance(s.chain, s.surface, s.cfg.free_clearance, s.cfg.dt, s.k_contact),
        landing(s.chain, s.surface, s.cfg.free_landing),
        both(&clearance, &landing) {
    set_free_penalty(solver, s.cfg, &clearance, &landing, &both);
  }
  FreePhaseProblem(const FreePhaseProblem&) = delete;
  FreePhaseProblem& operator=(const FreePhaseProblem&) = delete;

  IlqrSolver<Model> solver;
  const SurfaceClearance<N, 1> clearance;
  const LandingSpeed<N, 1> landing;
  const PenaltySum<state_dim(N)> both;
};

//! Plans the free phase of `problem` (FreePhaseProblem) from the start. Fills the summary's free-phase fields, the
//! iLQR trace and its cost history; returns the plan's feedback law u_k - K_k (x - x_k). The plan stays in
//! problem.solver.
template <int N>
FeedbackPolicy<state_dim(N), N> plan_free_phase(FreePhaseProblem<N>& problem, const TaskSetting<N>& s,
                                                StageReporter& report, TaskResult& res) {
  report("free-phase iLQR", 0.05);
  const TaskConfig& cfg = s.cfg;
  auto& solver = problem.solver;
  // Each iteration reports progress, so that a caller can stop a long solve there (Python's Ctrl-C).
  solver.set_iteration_observer([&](int iteration, Scalar) {
    report("free-phase iLQR", 0.05 + 0.5 * iteration / std::max(1, cfg.free_max_iterations));
  });
  const auto& plan = report.as_input_error(
      "task: no free-phase plan (Theorem 1) for this finger (model.*), start (start.*) and weights (free_phase.*): ",
      [&]() -> const IlqrResult<state_dim(N), N>& { return solver.solve(s.x_start()); });

  record_free_plan(s, plan, res);
  return FeedbackPolicy<state_dim(N), N>(plan);
}

//! plan_free_phase with a problem of its own, towards x_target.
template <int N>
FeedbackPolicy<state_dim(N), N> plan_free_phase(const TaskSetting<N>& s, const Vec<state_dim(N)>& x_target,
                                                StageReporter& report, TaskResult& res) {
  FreePhaseProblem<N> problem(s, x_target);
  return plan_free_phase(problem, s, report, res);
}

}  // namespace finger_lq::detail
