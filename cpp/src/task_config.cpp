// The tapping task's data: the reference problem and the validation of a task, compiled once.
#include "finger_lq/task_config.hpp"

#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>

#include "finger_lq/model/chain.hpp"

namespace finger_lq {

TaskConfig TaskConfig::paper() {
  TaskConfig c;
  const Scalar deg = M_PI / 180;
  c.theta_start = (VecX(3) << 78.41, 28.04, 28.09).finished() * deg;
  c.thetadot_start = VecX::Zero(3);
  c.theta0 = (VecX(3) << 60.0 * deg, 30.0 * deg, std::acos(Scalar(-0.6)) - M_PI / 2).finished();
  c.free_clearance.weight = 1e3;  // on; the constraint (free_clearance_method's default) keeps the margin to 1e-8 m
  c.free_clearance.margin = 5e-4;
  c.free_clearance.ramp = 0.15;
  return c;
}

namespace {
//! The straight finger's inertia about its first joint [kg m^2]: sum_i I_i + m_i r_i^2, r_i the distance of link
//! i's centre of mass from the first joint when every theta_j = 0. Independent of the posture; m L^2 for a finger.
Scalar straight_inertia(const ChainParams& p) {
  Scalar inertia = 0, base = 0;
  for (int i = 0; i < p.dof(); ++i) {
    const Scalar r = base + p.com_offsets[i];
    inertia += p.inertias[i] + p.masses[i] * r * r;
    base += p.lengths[i];
  }
  return inertia;
}
}  // namespace

FingerScales TaskConfig::finger_scales() const {
  // The reference: the paper's finger and timing. Each ratio is computed as x / x_paper with the same
  // arithmetic, so that it is exactly 1 for the paper's finger and the paper's weights stay bit for bit.
  const ChainParams paper_finger = ChainParams::paper();
  const Scalar paper_time = 0.5;  // t_contact of eq. 53's horizon (docs/reference_problem.md §4)
  FingerScales f;
  f.inertia = straight_inertia(chain);
  f.length = chain.lengths.sum();
  f.time = t_contact;
  f.inertia_ratio = f.inertia / straight_inertia(paper_finger);
  f.length_ratio = f.length / paper_finger.lengths.sum();
  f.time_ratio = f.time / paper_time;
  return f;
}

DesignWeights TaskConfig::design_weights() const {
  DesignWeights w;
  w.free_r = free_r;
  w.free_qf_angle = w.free_qf_rate = free_qf;
  w.contact_r1 = contact_r1;
  w.contact_r2 = contact_r2;
  w.contact_qf_angle = w.contact_qf_rate = contact_qf;
  if (weight_scaling == WeightScaling::Absolute) return w;
  const FingerScales f = finger_scales();
  const Scalar rI = f.inertia_ratio, rL = f.length_ratio, rT = f.time_ratio;
  const Scalar torque = rT * rT * rT / (rI * rI);  // 1 / (torque scale^2 x time scale), over the paper's
  w.free_r *= torque;
  w.contact_r2 *= torque;
  // The force error is measured in the geometric mean of the task's force (lambda_ref, the same for every finger)
  // and the finger's inertial force I/(L T^2): r1 x 1/(force scale^2 x time scale) = rL rT / rI.
  w.contact_r1 *= rL * rT / rI;
  w.free_qf_rate *= rT * rT;         // a joint rate's scale is 1/T
  w.contact_qf_rate *= rT * rT;
  return w;
}

TaskConfig TaskConfig::defaults() {
  TaskConfig c = paper();
  c.contact_discretisation = Discretisation::ZeroOrderHold;
  c.contact_torque_reference = TorqueReference::Equilibrium;
  return c;
}

TaskConfig TaskConfig::paper_as_printed() {
  TaskConfig c = paper();
  c.lambda_ref.reset();
  return c;
}

void TaskConfig::validate() const {
  // The chain's own messages name its fields (ChainParams: masses ...); a task names its keys, and
  // a list of the wrong size is measured against model.lengths, which sets n.
  try {
    chain.validate();
  } catch (const InvalidArgument& e) {
    std::string m = e.what();
    const std::string prefix = "ChainParams: ";
    if (m.compare(0, prefix.size(), prefix) == 0) m = "task: model." + m.substr(prefix.size());
    if (m.find("must have size") != std::string::npos)
      m += " (model.lengths has " + std::to_string(chain.lengths.size()) +
           " entries, one per link: model.masses, model.com_offsets and model.inertias need as many)";
    throw InvalidArgument(m, e.field().empty() ? std::string() : "model." + e.field());
  }
  const long n = chain.dof();
  const char* w = "task";
  // One link pressed on a line has no motion left to regulate (n - m = 0 in eq. 21).
  detail::require(n >= 2,
                  "task: model: the contact task needs at least 2 links (one is held still by the surface), got " +
                      std::to_string(n));
  detail::require_finite(surface_normal, w, "surface.normal");
  detail::require(surface_normal.norm() > 0, "task: surface.normal must be non-zero, got (0, 0)", "surface.normal");
  // Its length is taken as sqrt(x^2 + y^2): components beyond ~1e154 overflow it (and were then
  // reported as a start "through the surface").
  detail::require(
      std::isfinite(surface_normal.norm()),
      "task: surface.normal must be a direction of moderate length (its components' squares overflow), got (" +
          detail::fmt(surface_normal.x()) + ", " + detail::fmt(surface_normal.y()) + ")",
      "surface.normal");
  detail::require(std::isfinite(surface_offset), "task: surface.offset must be finite", "surface.offset");
  detail::require(std::isfinite(surface_shift), "task: surface.shift must be finite", "surface.shift");
  detail::require(restitution >= 0 && restitution <= 1,
                  "task: surface.restitution must lie in [0, 1], got " + detail::fmt(restitution),
                  "surface.restitution");
  detail::require_size(theta_start.size(), n, w, "start.theta_deg");
  detail::require_size(thetadot_start.size(), n, w, "start.thetadot_deg_s");
  detail::require_size(theta0.size(), n, w, "contact_phase.theta0_deg");
  detail::require_finite(theta_start, w, "start.theta_deg");
  detail::require_finite(thetadot_start, w, "start.thetadot_deg_s");
  detail::require_finite(theta0, w, "contact_phase.theta0_deg");
  auto positive = [](Scalar v, const char* key) {
    detail::require(std::isfinite(v) && v > 0, std::string("task: ") + key + " must be > 0, got " + detail::fmt(v),
                    key);
  };
  positive(dt, "timing.dt");
  positive(t_contact, "timing.t_contact");
  positive(t_final, "timing.t_final");
  positive(free_r, "free_phase.r");
  positive(contact_r2, "contact_phase.r2");
  detail::require(std::isfinite(free_qf) && free_qf >= 0,
                  "task: free_phase.qf must be >= 0, got " + detail::fmt(free_qf), "free_phase.qf");
  detail::require(std::isfinite(contact_qf) && contact_qf >= 0,
                  "task: contact_phase.qf must be >= 0, got " + detail::fmt(contact_qf), "contact_phase.qf");
  detail::require(std::isfinite(contact_r1) && contact_r1 >= 0,
                  "task: contact_phase.r1 must be >= 0, got " + detail::fmt(contact_r1), "contact_phase.r1");
  // Weights far from one another leave the Riccati recursions no digits (qf 1e300 overflowed, r2
  // 1e-300 lost positive definiteness): each positive weight within 1e-12 .. 1e12.
  const auto weight = [](Scalar v, const char* key) {
    detail::require(v == 0 || (v >= 1e-12 && v <= 1e12),
                    std::string("task: ") + key + " must be 0 or lie in [1e-12, 1e12], got " + detail::fmt(v), key);
  };
  weight(free_r, "free_phase.r");
  weight(free_qf, "free_phase.qf");
  weight(contact_r1, "contact_phase.r1");
  weight(contact_r2, "contact_phase.r2");
  weight(contact_qf, "contact_phase.qf");
  detail::require(std::isfinite(lambda0), "task: contact_phase.lambda0 must be finite", "contact_phase.lambda0");
  detail::require(std::isfinite(friction) && friction >= 0,
                  "task: surface.friction must be finite and >= 0, got " + detail::fmt(friction), "surface.friction");
  if (force_vector) {
    // The vector form is the reference; the magnitude and angle keys must describe it. 1e-12 (relative for the
    // magnitude, in rad for the angle): a file written by write_task_yaml carries all three at 17 digits, which
    // re-read agree to a few ulp; any disagreement a person writes is far larger.
    const Vec2 f = *force_vector;
    detail::require(f.allFinite() && f[0] > 0,
                    "task: contact_phase.force_vector_N must be finite with lambda_n > 0 (a force that pushes), got [" +
                        detail::fmt(f[0]) + ", " + detail::fmt(f[1]) + "]",
                    "contact_phase.force_vector_N");
    detail::require(lambda_ref && std::abs(*lambda_ref - f.norm()) <= 1e-12 * f.norm(),
                    "task: contact_phase.force_vector_N has magnitude " + detail::fmt(f.norm()) +
                        " N but contact_phase.lambda_ref is " + (lambda_ref ? detail::fmt(*lambda_ref) : "null") +
                        ": give one form of the force reference, or forms that agree",
                    "contact_phase.force_vector_N");
    const Scalar angle = std::atan2(f[1], f[0]);
    detail::require(std::abs(force_angle - angle) <= 1e-12,
                    "task: contact_phase.force_vector_N points " + detail::fmt(angle * 180 / M_PI) +
                        " deg from the normal but contact_phase.force_angle_deg is " +
                        detail::fmt(force_angle * 180 / M_PI) +
                        ": give one form of the force reference, or forms that agree",
                    "contact_phase.force_vector_N");
  }
  detail::require(std::isfinite(force_angle) && std::abs(force_angle) < M_PI / 2,
                  "task: contact_phase.force_angle_deg must lie in (-90, 90) deg, got " +
                      detail::fmt(force_angle * 180 / M_PI),
                  "contact_phase.force_angle_deg");
  detail::require(force_angle == 0 || friction > 0,
                  "task: contact_phase.force_angle_deg needs surface.friction > 0 (a frictionless line holds only a "
                  "normal force), got " + detail::fmt(force_angle * 180 / M_PI) + " deg with friction 0",
                  "contact_phase.force_angle_deg");
  if (lambda_ref)
    detail::require(std::isfinite(*lambda_ref), "task: contact_phase.lambda_ref must be finite",
                    "contact_phase.lambda_ref");
  detail::require(std::isfinite(success_lambda_tolerance) && success_lambda_tolerance > 0,
                  "task: success.lambda_tolerance must be > 0 and finite, got " + detail::fmt(success_lambda_tolerance),
                  "success.lambda_tolerance");
  detail::require(std::isfinite(success_posture_tolerance) && success_posture_tolerance > 0,
                  "task: success.posture_tolerance_deg must be > 0 and finite, got " +
                      detail::fmt(success_posture_tolerance * 180 / M_PI),
                  "success.posture_tolerance_deg");
  detail::require(substeps >= 1 && substeps <= 10000,
                  "task: timing.substeps must lie in [1, 10000], got " + std::to_string(substeps), "timing.substeps");
  free_clearance.validate("task");
  detail::require(std::isfinite(free_clearance_tolerance) && free_clearance_tolerance > 0,
                  "task: free_phase.clearance_tolerance must be > 0 and finite, got " +
                      detail::fmt(free_clearance_tolerance),
                  "free_phase.clearance_tolerance");
  free_landing.validate("task");
  detail::require(std::isfinite(approach_speed) && approach_speed >= 0,
                  "task: contact_phase.approach_speed must be >= 0 and finite, got " + detail::fmt(approach_speed),
                  "contact_phase.approach_speed");
  detail::require(approach_speed == 0 || contact_switch == ContactSwitch::TouchdownOrTime,
                  "task: contact_phase.approach_speed > 0 needs contact_phase.switch: touchdown_or_time (the servo "
                  "runs until a sensed touchdown), got switch: time",
                  "contact_phase.switch");
  detail::require(free_max_iterations >= 1 && free_max_iterations <= IlqrSettings::kMaxIterations,
                  "task: free_phase.max_iterations must lie in [1, 100000] (its trace is reserved up front), got " +
                      std::to_string(free_max_iterations),
                  "free_phase.max_iterations");
  detail::require(free_replan_every >= 0,
                  "task: free_phase.replan_every must be >= 0 control periods (0 = off), got " +
                      std::to_string(free_replan_every),
                  "free_phase.replan_every");
  // The cap on max_iterations only where re-plans run, so that a short plan's config stays valid without re-planning.
  detail::require(free_replan_iterations >= 1 &&
                      (free_replan_every == 0 || free_replan_iterations <= free_max_iterations),
                  "task: free_phase.replan_iterations must lie in [1, free_phase.max_iterations = " +
                      std::to_string(free_max_iterations) + "], got " + std::to_string(free_replan_iterations),
                  "free_phase.replan_iterations");
  detail::require(t_contact < t_final,
                  "task: timing.t_contact (" + detail::fmt(t_contact) + " s) must be before timing.t_final (" +
                      detail::fmt(t_final) + " s)",
                  "timing.t_contact");
  detail::require(t_switch >= 0 && t_switch <= t_contact,
                  "task: timing.t_switch must lie in [0, t_contact] = [0, " + detail::fmt(t_contact) + "] s, got " +
                      detail::fmt(t_switch),
                  "timing.t_switch");
  // On the ratio, before any integer conversion: lround of a ratio beyond long's range is
  // unspecified (it gave a step count of 0 for t_final / dt = 1e300, which then passed).
  detail::require(t_final / dt <= 1e7,
                  "task: timing.t_final / timing.dt must be at most 1e7 steps, got " + detail::fmt(t_final / dt),
                  "timing.t_final");
  // The memory the run needs, bounded before it starts (1e7 steps asked for ~17 GB and ended in
  // std::bad_alloc): per step, the free phase keeps ~6 matrices of (2n)^2 (linearisation, gains, value
  // Hessians) and the simulation and the series ~200 numbers; 8 bytes each.
  // With the actuator lag the free phase's state is z (3n) instead of x (2n).
  const double nx = (actuator_time_constant > 0 ? 3.0 : 2.0) * double(n);
  const double per_step_bytes = 8.0 * (6.0 * nx * nx + 200.0);
  const double need_bytes = per_step_bytes * (t_final / dt);
  constexpr double kMaxTaskBytes = 2.0 * 1024 * 1024 * 1024;
  detail::require(need_bytes <= kMaxTaskBytes,
                  "task: timing.t_final / timing.dt = " + detail::fmt(t_final / dt) + " steps for n = " +
                      std::to_string(n) + " joints would need about " + detail::fmt(need_bytes / 1e9) +
                      " GB; at most 2 GB (a larger timing.dt or a shorter timing.t_final)",
                  "timing.t_final");
  const auto on_grid = [&](Scalar t, const char* key) {
    detail::require(std::abs(t / dt - std::round(t / dt)) < 1e-6,
                    std::string("task: ") + key + " must be a whole number of timing.dt steps, got " + detail::fmt(t) +
                        " s with dt = " + detail::fmt(dt) + " s",
                    key);
  };
  on_grid(t_contact, "timing.t_contact");
  on_grid(t_switch, "timing.t_switch");
  on_grid(t_final, "timing.t_final");
  detail::require(std::isfinite(actuator_delay) && actuator_delay >= 0 && actuator_delay <= t_final,
                  "task: actuator.delay must lie in [0, t_final] = [0, " + detail::fmt(t_final) + "] s, got " +
                      detail::fmt(actuator_delay),
                  "actuator.delay");
  on_grid(actuator_delay, "actuator.delay");
  detail::require(std::isfinite(actuator_time_constant) && actuator_time_constant >= 0,
                  "task: actuator.time_constant must be finite and >= 0 [s], got " + detail::fmt(actuator_time_constant),
                  "actuator.time_constant");
  if (actuator_time_constant > 0) {
    // The designs discretise the lag by explicit Euler (control/lagged_model.hpp), which diverges at dt >= 2T.
    detail::require(dt < 2 * actuator_time_constant,
                    "task: actuator.time_constant must be 0 (no lag) or > timing.dt / 2 = " + detail::fmt(dt / 2) +
                        " s (the designs' Euler step of the lag diverges at dt >= 2T), got " +
                        detail::fmt(actuator_time_constant) + " s",
                    "actuator.time_constant");
  }
  // "On the grid" is relative to dt, so times far below one step passed it as step 0 (the fuzzer
  // found t_contact = 1e-9 s with dt = 1 s): each phase needs at least one controller step.
  detail::require(step_of(t_contact) >= 1,
                  "task: timing.t_contact must be at least one timing.dt step, got " + detail::fmt(t_contact) +
                      " s with dt = " + detail::fmt(dt) + " s",
                  "timing.t_contact");
  detail::require(steps_total() > step_of(t_contact),
                  "task: timing.t_final must be at least one timing.dt step after timing.t_contact, got " +
                      detail::fmt(t_final) + " s and " + detail::fmt(t_contact) + " s with dt = " + detail::fmt(dt) +
                      " s",
                  "timing.t_final");
  // The weights the designs use, after the finger scaling (design.weights): the same range, named by key (after
  // the timing checks: the time scale is t_contact).
  if (weight_scaling == WeightScaling::FingerScaled) {
    const DesignWeights dw = design_weights();
    const auto scaled = [](Scalar v, const char* key) {
      detail::require(v == 0 || (v >= 1e-12 && v <= 1e12),
                      std::string("task: ") + key +
                          " scaled to this finger (design.weights: finger_scaled) must be 0 or lie in [1e-12, 1e12], "
                          "got " +
                          detail::fmt(v) + " (design.weights: absolute uses the value as given)",
                      key);
    };
    scaled(dw.free_r, "free_phase.r");
    scaled(dw.free_qf_rate, "free_phase.qf");
    scaled(dw.contact_r1, "contact_phase.r1");
    scaled(dw.contact_r2, "contact_phase.r2");
    scaled(dw.contact_qf_rate, "contact_phase.qf");
  }
  const Chain<Dynamic> finger(chain);
  // The inertia matrix must be positive definite: a link whose centre of mass sits on its joint
  // (com_offsets 0, allowed) with no inertia of its own moves no mass when that joint turns.
  {
    const Eigen::SelfAdjointEigenSolver<MatX> eig(finger.mass_matrix(theta_start), Eigen::EigenvaluesOnly);
    const Scalar lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
    detail::require(lo > 1e-12 * hi,
                    "task: model: the inertia matrix is singular at start.theta_deg (eigenvalues " + detail::fmt(lo) +
                        " .. " + detail::fmt(hi) +
                        " kg m^2): a link whose centre of mass is on its joint "
                        "(model.com_offsets = 0) needs an inertia (model.inertias > 0)",
                    "model.inertias");
  }
  const Scalar phi_start =
      (surface_normal.normalized().dot(finger.fingertip(theta_start)) - surface_offset / surface_normal.norm()) -
      surface_shift;  // against the real surface, which the simulation uses
  detail::require(phi_start < 0,
                  "task: start.theta_deg puts the fingertip on or through the surface (Phi = " +
                      detail::fmt(phi_start) + " m; the free side is Phi < 0)",
                  "start.theta_deg");
}

}  // namespace finger_lq
