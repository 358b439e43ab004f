#pragma once
// run_task's first stage: the contact controller of Theorem 2 at the equilibrium (theta0, lambda0).
#include "finger_lq/control/constrained_lq.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

template <int N>
struct ContactStage {
  ConstrainedLqDesign<N, 1> design;
  ConstrainedLqController<N, 1> controller;
  int k_start;  //!< the task step at which the design's horizon starts (its k = 0)
};

//! The task step at which the contact design's horizon starts (its k = 0): contact_phase.horizon.
template <int N>
int contact_horizon_start(const TaskSetting<N>& s) {
  return s.cfg.contact_horizon == ContactHorizon::SwitchToEnd ? s.k_switch : s.k_contact;
}

//! Theorem 2's settings for m contact forces over the steps from k_start: eq. 54 in the terms of eq. 18
//! (docs/reference_problem.md), P = dt r1 I_m (r1 on each force component), R = dt r2, Qf = qf I, with the weights
//! scaled to this finger (design.weights; exactly eq. 54's for the paper's finger), and the task's design keys.
//! The force reference is the caller's (its size is m).
template <int N>
ConstrainedLqSettings contact_lq_settings(const TaskSetting<N>& s, int m, int k_start) {
  const TaskConfig& cfg = s.cfg;
  ConstrainedLqSettings lq = ConstrainedLqSettings::paper(s.n, m, cfg.dt, s.steps - k_start);
  lq.linearisation.projection = cfg.project_theta0 ? EquilibriumProjection::GaussNewton : EquilibriumProjection::None;
  const DesignWeights w = cfg.design_weights();
  lq.P = cfg.dt * w.contact_r1 * MatX::Identity(m, m);
  lq.R = cfg.dt * w.contact_r2 * MatX::Identity(s.n, s.n);
  lq.Qf = w.contact_qf_angle * MatX::Identity(2 * s.n, 2 * s.n);
  lq.Qf.bottomRightCorner(s.n, s.n) = w.contact_qf_rate * MatX::Identity(s.n, s.n);
  lq.discretisation = cfg.contact_discretisation;
  lq.u_ref_at_equilibrium = cfg.contact_torque_reference == TorqueReference::Equilibrium;
  return lq;
}

//! The summary's design fields of a contact design (theta0_phi is the caller's: it depends on the constraint),
//! and the design-time stability check (design.stability_check: error refuses an unstable loop in one line).
//! `Design` is a ConstrainedLqDesign or, with the actuator lag, a LaggedConstrainedLqDesign (its state z starts with
//! theta as x does; `projected` is its chain linearisation's).
template <class Design>
void record_contact_design(const Design& design, const TaskConfig& cfg, int n, TaskSummary& sum, bool projected) {
  sum.theta0_used = design.linearisation.x0.head(n);
  sum.theta0_source = projected ? Theta0Source::Projected : Theta0Source::AsGiven;
  sum.relative_degree_sigma = design.realisation.degrees.sigma;
  sum.relative_degree_r = design.realisation.degrees.r;
  sum.reduced_dim = design.reduced_dim();
  sum.contact_horizon_steps = design.horizon();
  sum.loop_spectral_radius = design.loop.spectral_radius;
  sum.loop_design_model_spectral_radius = design.loop.design_model_spectral_radius;
  if (!design.loop.stable() && cfg.stability_check == StabilityCheck::Error)
    throw InvalidArgument("task: the contact design's closed loop is unstable on the linear model (spectral radius " +
                          detail::fmt(design.loop.spectral_radius) +
                          " >= 1 on the exact ZOH model; design.discretisation, design.weights, contact_phase.r1, r2, "
                          "qf; design.stability_check: warn runs it anyway)");
}

//! Designs the contact controller over the window the config names and fills the summary's design fields.
template <int N>
ContactStage<N> design_contact(const TaskSetting<N>& s, StageReporter& report, TaskSummary& sum) {
  report("contact design", 0);
  const TaskConfig& cfg = s.cfg;
  const int k_start = contact_horizon_start(s);
  ConstrainedLqSettings lq = contact_lq_settings(s, 1, k_start);
  if (cfg.lambda_ref) lq.lambda_ref = VecX::Constant(1, *cfg.lambda_ref);
  const Vec<N> theta0 = cfg.theta0;
  auto design = report.as_input_error(
      "task: no contact controller (Theorem 2) for this finger (model.*), posture (contact_phase.theta0_deg) and "
      "weights (contact_phase.r1, r2, qf): ",
      [&] { return design_constrained_lq(s.chain, s.surface, theta0, Vec<1>(cfg.lambda0), lq); });
  record_contact_design(design, cfg, s.n, sum, design.linearisation.projected);
  sum.theta0_phi = design.linearisation.phi[0];
  ConstrainedLqController<N, 1> controller(design);
  return {std::move(design), std::move(controller), k_start};
}

}  // namespace finger_lq::detail
