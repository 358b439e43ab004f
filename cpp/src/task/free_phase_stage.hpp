#pragma once
// run_task's second stage: the free-phase plan of Theorem 1 (eq. 53) towards the contact equilibrium.
#include <algorithm>
#include <limits>
#include <vector>

#include "finger_lq/control/clearance_lagrangian.hpp"
#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/landing_speed.hpp"
#include "finger_lq/control/quadratic_cost.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "series_table.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! What the augmented Lagrangian's outer loop adds to one solve's record: every inner solve's trace (one after the
//! other, numbered on), their iterations, and the cost without the clearance term. The cost history stays the last
//! solve's: each solve's own is non-increasing (robust mode), but a new multiplier or penalty changes the cost being
//! minimised, so the chained histories would rise between solves.
struct FreePhaseOuter {
  std::vector<IlqrIteration> trace;
  int iterations = 0;
  Scalar cost = 0;
  ClearanceLagrangianOutcome outcome;
};

//! The summary's free-phase fields, the iLQR trace and its cost history from the plan (of x, or of z with the
//! actuator lag: theta leads both); `outer`: the augmented Lagrangian's, whose traces and iterations replace the plan's.
template <int N, int NX, int NU>
void record_free_plan(const TaskSetting<N>& s, const IlqrResult<NX, NU>& plan, TaskResult& res,
                      const FreePhaseOuter* outer = nullptr) {
  TaskSummary& sum = res.summary;
  sum.ilqr_status = plan.status;
  sum.ilqr_iterations = outer ? outer->iterations : plan.iterations;
  sum.ilqr_cost = outer ? outer->cost : plan.cost;
  sum.ilqr_relative_gradient = plan.relative_gradient;
  sum.plan_max_phi = -std::numeric_limits<Scalar>::infinity();
  for (int k = 0; k < s.k_contact; ++k)
    sum.plan_max_phi = std::max(sum.plan_max_phi, s.surface.value(s.chain.fingertip(plan.x[k].head(s.n)))[0]);
  if (outer) {
    sum.plan_max_clearance_violation = outer->outcome.max_violation;
    sum.clearance_updates = outer->outcome.updates;
    sum.clearance_inner_solves = outer->outcome.inner_solves;
    // The constraint not met within the outer loop's updates: the plan is not the one asked for.
    if (!outer->outcome.satisfied && plan.status == IlqrStatus::Converged) sum.ilqr_status = IlqrStatus::IterationLimit;
  }
  const std::vector<IlqrIteration>& trace = outer ? outer->trace : plan.trace;
  res.ilqr_cost_history = plan.cost_history;
  res.trace_columns = trace_columns();
  res.ilqr_trace.resize(static_cast<Eigen::Index>(trace.size()), static_cast<Eigen::Index>(std::size(kTraceTable)));
  for (std::size_t i = 0; i < trace.size(); ++i)
    for (std::size_t c = 0; c < std::size(kTraceTable); ++c)
      res.ilqr_trace(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c)) = kTraceTable[c].value(trace[i]);
}

//! The outer loop's settings from the task (free_phase.clearance_tolerance; the rest are the method's defaults).
inline ClearanceLagrangianSettings clearance_lagrangian_settings(const TaskConfig& cfg) {
  ClearanceLagrangianSettings st;
  st.tolerance = cfg.free_clearance_tolerance;
  return st;
}

//! The free phase's clearance by the augmented Lagrangian (clearance_lagrangian.hpp) on a state of size Z whose head
//! is theta: the outer loop of `al` around `solver` from x0, with the landing term beside it if on (`al_and_landing`
//! their sum; both owned by the caller). Fills `outer`; returns the plan (the last inner solve's). It leaves the
//! solver with the augmented term at its final multipliers and penalty (and the landing term), so that a re-plan
//! (free_phase_mpc.hpp) solves the plan's own constrained problem; `al` must outlive those re-plans.
template <int N, class Model, int Z = Model::NX>
const IlqrResult<Z, Model::NU>& solve_free_with_lagrangian(IlqrSolver<Model>& solver, const TaskSetting<N>& s,
                                                            const Vec<Z>& x0, const RunningPenalty<Z>* landing,
                                                            ClearanceLagrangian<N, 1, Z>& al,
                                                            const RunningPenalty<Z>* al_and_landing,
                                                            FreePhaseOuter& outer) {
  const TaskConfig& cfg = s.cfg;
  const RunningPenalty<Z>* constrained = cfg.free_landing.enabled() ? al_and_landing : &al;
  solver.set_running_penalty(constrained);
  outer.outcome = solve_with_clearance(
      solver, al, x0, [&](const IlqrResult<Z, Model::NU>& r, const ClearanceLagrangianOutcome&) {
        const int first = outer.trace.empty() ? 0 : outer.trace.back().iteration + 1;
        for (IlqrIteration it : r.trace) {
          it.iteration += first;
          outer.trace.push_back(it);
        }
      });
  outer.iterations = outer.outcome.inner_iterations;
  // The cost of eq. 53 (and the landing term) at the plan, without the clearance's multiplier term.
  solver.set_running_penalty(cfg.free_landing.enabled() ? landing : nullptr);
  const auto& plan = solver.result();
  outer.cost = solver.total_cost(plan.x, plan.u);
  solver.set_running_penalty(constrained);
  return plan;
}

//! solve_free_with_lagrangian with an outer loop of its own, which ends with the call: the solver is left without
//! a running penalty (nothing re-plans with it).
template <int N, class Model, int Z = Model::NX>
const IlqrResult<Z, Model::NU>& solve_free_with_lagrangian(IlqrSolver<Model>& solver, const TaskSetting<N>& s,
                                                            const Vec<Z>& x0, const RunningPenalty<Z>* landing,
                                                            FreePhaseOuter& outer) {
  ClearanceLagrangian<N, 1, Z> al(s.chain, s.surface, s.cfg.free_clearance, clearance_lagrangian_settings(s.cfg),
                                  s.cfg.dt, s.k_contact);
  const PenaltySum<Z> al_and_landing(&al, landing);
  const auto& plan = solve_free_with_lagrangian(solver, s, x0, landing, al, &al_and_landing, outer);
  solver.set_running_penalty(nullptr);
  return plan;
}

//! Gives the free-phase iLQR the running penalty the task asks for: the surface clearance, the landing speed, both
//! (their sum) or none. The one choice for the paper's state x and the lagged z (lagged_task_stages.hpp).
template <class Solver, int Z>
void set_free_penalty(Solver& solver, const TaskConfig& cfg, const RunningPenalty<Z>* clearance,
                      const RunningPenalty<Z>* landing, const RunningPenalty<Z>* both) {
  // The augmented Lagrangian sets its own (solve_free_with_lagrangian).
  if (cfg.free_clearance.enabled() && cfg.free_clearance_method == ClearanceMethod::AugmentedLagrangian) return;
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
//! state), with the surface clearance (as a penalty, or as a constraint by the augmented Lagrangian) and the
//! soft-landing term if the config enables them. The solver and the penalties it points to live together (not
//! copyable), so that the re-planning of the free phase (free_phase_mpc.hpp) can keep solving the plan's problem,
//! the constraint's final multipliers included, during the simulation.
template <int N>
struct FreePhaseProblem {
  using Model = EulerChainModel<N>;
  FreePhaseProblem(const TaskSetting<N>& s, const Vec<state_dim(N)>& x_target)
      : solver(Model(s.chain), free_phase_cost(s, x_target), s.cfg.dt, s.k_contact, free_phase_settings(s.cfg)),
        clearance(s.chain, s.surface, s.cfg.free_clearance, s.cfg.dt, s.k_contact),
        landing(s.chain, s.surface, s.cfg.free_landing),
        both(&clearance, &landing),
        lagrangian(s.chain, s.surface, s.cfg.free_clearance, clearance_lagrangian_settings(s.cfg), s.cfg.dt,
                   s.k_contact),
        lagrangian_and_landing(&lagrangian, &landing) {
    set_free_penalty(solver, s.cfg, &clearance, &landing, &both);
  }
  FreePhaseProblem(const FreePhaseProblem&) = delete;
  FreePhaseProblem& operator=(const FreePhaseProblem&) = delete;

  IlqrSolver<Model> solver;
  const SurfaceClearance<N, 1> clearance;
  const LandingSpeed<N, 1> landing;
  const PenaltySum<state_dim(N)> both;
  ClearanceLagrangian<N, 1, state_dim(N)> lagrangian;  // its multipliers: the plan's, kept for the re-plans
  const PenaltySum<state_dim(N)> lagrangian_and_landing;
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
  const bool lagrangian =
      cfg.free_clearance.enabled() && cfg.free_clearance_method == ClearanceMethod::AugmentedLagrangian;
  FreePhaseOuter outer;
  const auto& plan = report.as_input_error(
      "task: no free-phase plan (Theorem 1) for this finger (model.*), start (start.*) and weights (free_phase.*): ",
      [&]() -> const IlqrResult<state_dim(N), N>& {
        if (lagrangian)
          return solve_free_with_lagrangian(solver, s, s.x_start(), &problem.landing, problem.lagrangian,
                                            &problem.lagrangian_and_landing, outer);
        return solver.solve(s.x_start());
      });

  record_free_plan(s, plan, res, lagrangian ? &outer : nullptr);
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
