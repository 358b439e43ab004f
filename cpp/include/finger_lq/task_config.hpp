#pragma once
//! The tapping task of section IV as data: the finger, the surface, the start, the timing and
//! both controllers' costs. SI units and radians; the YAML loader converts `_deg` keys.
//! `TaskConfig::paper()` is the reference problem of problem.md with the force reference that
//! Fig. 4 needs; `paper_as_printed()` uses the printed cost of eq. 54 (no force reference).
#include <cmath>
#include <optional>
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/chain_params.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "finger_lq/sim/sim_settings.hpp"

namespace finger_lq {

//! Over which window the constrained-LQ controller (Theorem 2) is designed.
enum class ContactHorizon {
  SwitchToEnd,  //!< from the switch time to t_final (default: the controller runs over all of it)
  PaperWindow,  //!< the paper's 500-600 ms: from t_contact to t_final
};

struct TaskConfig {
  // ---- model and surface
  std::string model_preset = "paper";       //!< the preset `chain` started from (paper | uniform)
  ChainParams chain = ChainParams::paper();  //!< the finger
  Vec2 surface_normal = Vec2(1, 0);          //!< surface line normal (normalised); Phi = n.p - offset
  Scalar surface_offset = 0;                 //!< [m]
  //! [m] where the real surface lies along its normal relative to the modelled one (surface
  //! uncertainty): the simulation sees the shifted surface, the controllers are designed for the
  //! modelled one. 0 (the paper): the model is right.
  Scalar surface_shift = 0;
  ContactModel contact_model = ContactModel::Bilateral;
  Scalar restitution = 0;                    //!< impact restitution coefficient in [0, 1]; 0 = plastic

  // ---- start state
  VecX theta_start;     //!< [rad] (n); paper: (78.41, 28.04, 28.09) deg
  VecX thetadot_start;  //!< [rad/s] (n); paper: rest

  // ---- timing
  Scalar dt = 1e-3;         //!< controller period and discretisation step [s]
  Scalar t_contact = 0.5;   //!< planned contact time: the free phase's horizon [s]
  Scalar t_switch = 0.35;   //!< switch from iLQR to the constrained-LQ controller [s]
  Scalar t_final = 0.6;     //!< end of the task [s]
  int substeps = 10;        //!< RK4 substeps per controller period in the simulation

  // ---- free phase (Theorem 1, eq. 53)
  IlqrMode free_mode = IlqrMode::Robust;  //!< iLQR algorithm (robust: the default)
  Scalar free_r = 1e-4;        //!< control weight r (running cost 1/2 dt r u^T u)
  Scalar free_qf = 1;          //!< terminal weight Qf = qf I
  int free_max_iterations = 200;
  //! Keeps the planned swing on the free side of the surface (not in the paper; weight 0 = off,
  //! eq. 53 alone). The paper's task needs it: eq. 53's optimum passes ~2.3 mm through the
  //! surface at 0.29-0.47 s (surface_clearance.hpp). paper() turns it on.
  SurfaceClearanceSettings free_clearance;

  // ---- contact phase (Theorem 2, eq. 54)
  VecX theta0;                  //!< constrained equilibrium [rad] (n); paper: (60, 30, 36.8699) deg
  bool project_theta0 = false;  //!< project theta0 onto Phi = 0 before linearising
  Scalar lambda0 = 0.1;         //!< equilibrium multiplier [N]
  Scalar contact_r1 = 1e-3;     //!< multiplier weight r1 (P = dt r1)
  Scalar contact_r2 = 1e-4;     //!< torque weight r2 (R = dt r2)
  Scalar contact_qf = 1;        //!< terminal weight Qf = qf I
  std::optional<Scalar> lambda_ref = 0.1;  //!< force reference [N]; none = the printed cost of eq. 54
  ContactHorizon contact_horizon = ContactHorizon::SwitchToEnd;

  int dof() const { return chain.dof(); }
  int steps_total() const { return static_cast<int>(std::lround(t_final / dt)); }
  int step_of(Scalar t) const { return static_cast<int>(std::lround(t / dt)); }

  //! The reference problem (problem.md) with lambda_ref = 0.1, which Fig. 4 needs.
  static TaskConfig paper() {
    TaskConfig c;
    const Scalar deg = M_PI / 180;
    c.theta_start = (VecX(3) << 78.41, 28.04, 28.09).finished() * deg;
    c.thetadot_start = VecX::Zero(3);
    c.theta0 = (VecX(3) << 60.0 * deg, 30.0 * deg, std::acos(Scalar(-0.6)) - M_PI / 2).finished();
    c.free_clearance.weight = 1e3;  // with the margin: the plan stays 2.7 um clear in 25 iterations
    c.free_clearance.margin = 5e-4;
    c.free_clearance.ramp = 0.15;
    return c;
  }
  //! The paper's cost exactly as printed (eq. 54): no force reference.
  static TaskConfig paper_as_printed() {
    TaskConfig c = paper();
    c.lambda_ref.reset();
    return c;
  }

  //! Throws InvalidArgument naming the field (with the YAML key where there is one).
  void validate() const {
    chain.validate();
    const long n = chain.dof();
    const char* w = "task";
    detail::require_finite(surface_normal, w, "surface.normal");
    detail::require(surface_normal.norm() > 0, "task: surface.normal must be non-zero, got (0, 0)");
    detail::require(std::isfinite(surface_offset), "task: surface.offset must be finite");
    detail::require(std::isfinite(surface_shift), "task: surface.shift must be finite");
    detail::require(restitution >= 0 && restitution <= 1,
                    "task: surface.restitution must lie in [0, 1], got " + detail::fmt(restitution));
    detail::require_size(theta_start.size(), n, w, "start.theta_deg");
    detail::require_size(thetadot_start.size(), n, w, "start.thetadot_deg_s");
    detail::require_size(theta0.size(), n, w, "contact_phase.theta0_deg");
    detail::require_finite(theta_start, w, "start.theta_deg");
    detail::require_finite(thetadot_start, w, "start.thetadot_deg_s");
    detail::require_finite(theta0, w, "contact_phase.theta0_deg");
    auto positive = [](Scalar v, const char* key) {
      detail::require(std::isfinite(v) && v > 0, std::string("task: ") + key + " must be > 0, got " + detail::fmt(v));
    };
    positive(dt, "timing.dt");
    positive(t_contact, "timing.t_contact");
    positive(t_final, "timing.t_final");
    positive(free_r, "free_phase.r");
    positive(contact_r2, "contact_phase.r2");
    detail::require(std::isfinite(free_qf) && free_qf >= 0, "task: free_phase.qf must be >= 0, got " + detail::fmt(free_qf));
    detail::require(std::isfinite(contact_qf) && contact_qf >= 0,
                    "task: contact_phase.qf must be >= 0, got " + detail::fmt(contact_qf));
    detail::require(std::isfinite(contact_r1) && contact_r1 >= 0,
                    "task: contact_phase.r1 must be >= 0, got " + detail::fmt(contact_r1));
    detail::require(std::isfinite(lambda0), "task: contact_phase.lambda0 must be finite");
    if (lambda_ref) detail::require(std::isfinite(*lambda_ref), "task: contact_phase.lambda_ref must be finite");
    detail::require(substeps >= 1 && substeps <= 10000,
                    "task: timing.substeps must lie in [1, 10000], got " + std::to_string(substeps));
    free_clearance.validate("task");
    detail::require(free_max_iterations >= 1,
                    "task: free_phase.max_iterations must be >= 1, got " + std::to_string(free_max_iterations));
    detail::require(t_contact < t_final, "task: timing.t_contact (" + detail::fmt(t_contact) +
                                             " s) must be before timing.t_final (" + detail::fmt(t_final) + " s)");
    detail::require(t_switch >= 0 && t_switch <= t_contact,
                    "task: timing.t_switch must lie in [0, t_contact] = [0, " + detail::fmt(t_contact) + "] s, got " +
                        detail::fmt(t_switch));
    // On the ratio, before any integer conversion: lround of a ratio beyond long's range is
    // unspecified (it gave a step count of 0 for t_final / dt = 1e300, which then passed).
    detail::require(t_final / dt <= 1e7, "task: timing.t_final / timing.dt must be at most 1e7 steps, got " +
                                             detail::fmt(t_final / dt));
    const auto on_grid = [&](Scalar t, const char* key) {
      detail::require(std::abs(t / dt - std::round(t / dt)) < 1e-6,
                      std::string("task: ") + key + " must be a whole number of timing.dt steps, got " + detail::fmt(t) +
                          " s with dt = " + detail::fmt(dt) + " s");
    };
    on_grid(t_contact, "timing.t_contact");
    on_grid(t_switch, "timing.t_switch");
    on_grid(t_final, "timing.t_final");
    // "On the grid" is relative to dt, so times far below one step passed it as step 0 (the fuzzer
    // found t_contact = 1e-9 s with dt = 1 s): each phase needs at least one controller step.
    detail::require(step_of(t_contact) >= 1, "task: timing.t_contact must be at least one timing.dt step, got " +
                                                 detail::fmt(t_contact) + " s with dt = " + detail::fmt(dt) + " s");
    detail::require(steps_total() > step_of(t_contact),
                    "task: timing.t_final must be at least one timing.dt step after timing.t_contact, got " +
                        detail::fmt(t_final) + " s and " + detail::fmt(t_contact) + " s with dt = " + detail::fmt(dt) +
                        " s");
    const Chain<Dynamic> finger(chain);
    const Scalar phi_start =
        (surface_normal.normalized().dot(finger.fingertip(theta_start)) - surface_offset / surface_normal.norm()) -
        surface_shift;  // against the real surface, which the simulation uses
    detail::require(phi_start < 0, "task: start.theta_deg puts the fingertip on or through the surface (Phi = " +
                                       detail::fmt(phi_start) + " m; the free side is Phi < 0)");
  }
};

}  // namespace finger_lq
