#pragma once
//! The tapping task of section IV as data: the finger, the surface, the start, the timing and
//! both controllers' costs. SI units and radians; the YAML loader converts `_deg` keys.
//! `TaskConfig::paper()` is the reference problem of docs/reference_problem.md with the force reference that
//! Fig. 4 needs; `paper_as_printed()` uses the printed cost of eq. 54 (no force reference).
#include <cmath>
#include <optional>
#include <string>

#include "finger_lq/control/ilqr_settings.hpp"
#include "finger_lq/control/landing_speed_settings.hpp"
#include "finger_lq/control/surface_clearance_settings.hpp"
#include "finger_lq/control/zoh.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/actuator.hpp"
#include "finger_lq/model/chain_params.hpp"
#include "finger_lq/sim/sim_settings.hpp"

namespace finger_lq {

//! Over which window the constrained-LQ controller (Theorem 2) is designed.
enum class ContactHorizon {
  SwitchToEnd,  //!< from the switch time to t_final (default: the controller runs over all of it)
  PaperWindow,  //!< the paper's 500-600 ms: from t_contact to t_final
};

//! Every horizon, the default first (the order task files and their messages list them in). Their names
//! are to_string's, written once: the task files (contact_phase.horizon) and Python's ContactHorizon use it.
inline constexpr ContactHorizon kContactHorizons[] = {ContactHorizon::SwitchToEnd, ContactHorizon::PaperWindow};

inline const char* to_string(ContactHorizon h) {
  switch (h) {
    case ContactHorizon::SwitchToEnd:
      return "switch_to_end";
    case ContactHorizon::PaperWindow:
      return "paper_window";
  }
  return "?";
}

//! When the contact controller (Theorem 2) takes over from the free phase's iLQR law.
enum class ContactSwitch {
  Time,             //!< at t_switch (the paper), whatever the fingertip does
  TouchdownOrTime,  //!< at t_switch or at the first control instant after a sensed touchdown, whichever comes first;
                    //!< the controller's equilibrium then moves to the surface where it touched (sensed_contact.hpp)
};

//! Both, the default first.
inline constexpr ContactSwitch kContactSwitches[] = {ContactSwitch::Time, ContactSwitch::TouchdownOrTime};

inline const char* to_string(ContactSwitch s) { return s == ContactSwitch::Time ? "time" : "touchdown_or_time"; }

//! What the contact design's torque weight r2 (eq. 54) weights.
enum class TorqueReference {
  Zero,         //!< tau itself, as eq. 54 prints (paper())
  Equilibrium,  //!< tau - u0, the deviation from the equilibrium torque u0 = J_Phi^T lambda0 (defaults())
};

//! Both, the task's default (TaskConfig::defaults()) first.
inline constexpr TorqueReference kTorqueReferences[] = {TorqueReference::Equilibrium, TorqueReference::Zero};

inline const char* to_string(TorqueReference r) { return r == TorqueReference::Zero ? "zero" : "equilibrium"; }

//! The presets TaskConfig::model_preset names (model.preset in task files), written once; the default first.
inline constexpr const char* kModelPresetPaper = "paper";      //!< ChainParams::paper()
inline constexpr const char* kModelPresetUniform = "uniform";  //!< ChainParams::uniform(n)
inline constexpr const char* kModelPresets[] = {kModelPresetPaper, kModelPresetUniform};

//! How the weights of eqs. 53-54 (free_phase.r, qf; contact_phase.r1, r2, qf) are read.
enum class WeightScaling {
  //! As the paper finger's weights, carried over to this finger by its scales (FingerScales): a finger of
  //! another size gets the weights that make its task the paper's, in its own units. For the paper's
  //! finger and the paper's timing every ratio is exactly 1 and the weights are used as given (the default).
  FingerScaled,
  Absolute,  //!< used as given, in SI units, for any finger (the paper's numbers are then tuned to one finger)
};

inline constexpr WeightScaling kWeightScalings[] = {WeightScaling::FingerScaled, WeightScaling::Absolute};

inline const char* to_string(WeightScaling w) {
  switch (w) {
    case WeightScaling::FingerScaled:
      return "finger_scaled";
    case WeightScaling::Absolute:
      return "absolute";
  }
  return "?";
}

//! What the design-time stability check does with a contact design whose closed loop is not stable on
//! the exact (zero-order-hold) linear model (spectral radius >= 1).
enum class StabilityCheck {
  Warn,   //!< run it, and say so (summary.json contact_design.loop_stable, a WARNING line from the CLI)
  Error,  //!< refuse the task with a one-line error naming the radius
};

inline constexpr StabilityCheck kStabilityChecks[] = {StabilityCheck::Warn, StabilityCheck::Error};

inline const char* to_string(StabilityCheck c) { return c == StabilityCheck::Warn ? "warn" : "error"; }

//! The scales a finger and a task are measured in (TaskConfig::finger_scales), and their ratios to the
//! paper's finger and timing (ChainParams::paper(), t_contact = 0.5 s). Weights in the finger-scaled form
//! are multiplied by products of these ratios; for the paper's task each ratio is exactly 1.
struct FingerScales {
  Scalar inertia = 0;  //!< [kg m^2] the straight finger's inertia about its first joint: sum I_i + m_i r_i^2
  Scalar length = 0;   //!< [m] the finger's length, sum l_i
  Scalar time = 0;     //!< [s] the task's time scale: t_contact, the free phase's horizon
  Scalar inertia_ratio = 1, length_ratio = 1, time_ratio = 1;  //!< each over the paper's
};

//! The weights the designs use (TaskConfig::design_weights), in SI units. Qf = diag(qf_angle I, qf_rate I).
struct DesignWeights {
  Scalar free_r = 0, free_qf_angle = 0, free_qf_rate = 0;
  Scalar contact_r1 = 0, contact_r2 = 0, contact_qf_angle = 0, contact_qf_rate = 0;
};

struct TaskConfig {
  // ---- model and surface
  std::string model_preset = kModelPresetPaper;  //!< the preset `chain` started from (kModelPresets)
  ChainParams chain = ChainParams::paper();      //!< the finger
  Vec2 surface_normal = Vec2(1, 0);              //!< surface line normal (normalised); Phi = n.p - offset
  Scalar surface_offset = 0;                     //!< [m]
  //! [m] where the real surface lies along its normal relative to the modelled one (surface
  //! uncertainty): the simulation sees the shifted surface, the controllers are designed for the
  //! modelled one. 0 (the paper): the model is right.
  Scalar surface_shift = 0;
  ContactModel contact_model = ContactModel::Bilateral;
  Scalar restitution = 0;  //!< impact restitution coefficient in [0, 1]; 0 = plastic
  //! Coulomb friction coefficient mu >= 0 of a point contact (issue 19). 0 (the paper): the frictionless line,
  //! the force along the normal by construction. > 0: once touched, the fingertip sticks at its contact point
  //! while |lambda_t| <= mu lambda_n (sim/friction_simulator.hpp: slip, re-stick, lift-off when unilateral),
  //! and the contact design holds the force vector force_target() (control/point_contact_design.hpp).
  Scalar friction = 0;

  // ---- actuator (issue 18)
  //! [s] transport delay of the command (the neural path): the controllers' command of step k acts at step
  //! k + actuator_delay / dt (sim/delayed_policy.hpp); before the first one arrives the joints hold the torque
  //! that keeps the start posture at rest (gravity). A whole number of timing.dt steps. 0 (the paper): none.
  //! The designs do not account for it (control/delayed_loop.hpp measures what it does to their loops).
  Scalar actuator_delay = 0;
  //! [s] time constant T of the first-order lag of each joint's torque on its command, tau' = (u - tau) / T
  //! (model/actuator.hpp). 0 (the paper): tau = u. > 0: the simulated joints get the lagged torque
  //! (sim/lagged_policy.hpp), and the free-phase iLQR (LaggedChainModel) and the contact design
  //! (design_lagged_constrained_lq) act on z = (theta, thetadot, tau); it must exceed timing.dt / 2.
  Scalar actuator_time_constant = 0;

  // ---- start state
  VecX theta_start;     //!< [rad] (n); paper: (78.41, 28.04, 28.09) deg
  VecX thetadot_start;  //!< [rad/s] (n); paper: rest

  // ---- timing
  Scalar dt = 1e-3;        //!< controller period and discretisation step [s]
  Scalar t_contact = 0.5;  //!< planned contact time: the free phase's horizon [s]
  Scalar t_switch = 0.35;  //!< switch from iLQR to the constrained-LQ controller [s]
  Scalar t_final = 0.6;    //!< end of the task [s]
  int substeps = 10;       //!< RK4 substeps per controller period in the simulation

  // ---- free phase (Theorem 1, eq. 53)
  IlqrMode free_mode = IlqrMode::Robust;  //!< iLQR algorithm (robust: the default)
  Scalar free_r = 1e-4;                   //!< control weight r (running cost 1/2 dt r u^T u)
  Scalar free_qf = 1;                     //!< terminal weight Qf = qf I
  int free_max_iterations = 200;
  //! Keeps the planned swing on the free side of the surface (not in the paper; weight 0 = off,
  //! eq. 53 alone). The paper's task needs it: eq. 53's optimum passes ~2.3 mm through the
  //! surface at 0.29-0.47 s (surface_clearance.hpp). paper() turns it on.
  SurfaceClearanceSettings free_clearance;
  //! How the clearance is kept (free_phase.clearance_method): the constraint Phi + margin_k <= 0 by an augmented
  //! Lagrangian (the default; clearance_weight > 0 only turns it on) or the penalty (clearance_weight is its w).
  ClearanceMethod free_clearance_method = ClearanceMethod::AugmentedLagrangian;
  //! [m] augmented_lagrangian: the plan may pass the margin by at most this (clearance_lagrangian.hpp).
  Scalar free_clearance_tolerance = 1e-8;
  //! The soft landing (issue 15, item 3; not in the paper; weight 0 = off): a running term on the fingertip's
  //! speed towards the surface within a band of it (landing_speed.hpp).
  LandingSpeedSettings free_landing;
  //! Receding-horizon re-planning (issue 15, item 4; not in the paper): every this many control periods the
  //! simulation's free law re-solves the plan's iLQR from the measured state towards the modelled contact at
  //! t_contact (free_phase_mpc.hpp). 0 (the paper): the plan's feedback law throughout.
  int free_replan_every = 0;
  //! The iteration cap of one re-plan (real-time iteration: each iteration is a backward and a forward pass over the
  //! remaining steps), in [1, free_max_iterations].
  int free_replan_iterations = 1;

  // ---- contact phase (Theorem 2, eq. 54)
  VecX theta0;                             //!< constrained equilibrium [rad] (n); paper: (60, 30, 36.8699) deg
  bool project_theta0 = false;             //!< project theta0 onto Phi = 0 before linearising
  Scalar lambda0 = 0.1;                    //!< equilibrium multiplier [N]
  Scalar contact_r1 = 1e-3;                //!< multiplier weight r1 (P = dt r1)
  Scalar contact_r2 = 1e-4;                //!< torque weight r2 (R = dt r2)
  Scalar contact_qf = 1;                   //!< terminal weight Qf = qf I
  std::optional<Scalar> lambda_ref = 0.1;  //!< force reference [N]; none = the printed cost of eq. 54
  //! [rad] the direction of the force (lambda0's and lambda_ref's) from the surface normal, towards the tangent
  //! t = n turned by +90 deg (model/point_contact.hpp); anything but 0 needs friction > 0.
  Scalar force_angle = 0;
  //! [N] the force reference as a vector (lambda_n, lambda_t) in the surface's frame (contact_phase.force_vector_N);
  //! none: lambda_ref at force_angle. When given it is the reference (force_target()) and lambda_ref and force_angle
  //! must be its magnitude and direction to 1e-12 (validate(); set_force_vector() sets all three; the YAML reader
  //! fills those the file does not give).
  std::optional<Vec2> force_vector;
  ContactHorizon contact_horizon = ContactHorizon::SwitchToEnd;
  TorqueReference contact_torque_reference = TorqueReference::Zero;  //!< what r2 weights (eq. 54: tau itself)
  //! Contact sensing (issue 15): the fixed switch at t_switch (the paper) or at the sensed touchdown if earlier.
  ContactSwitch contact_switch = ContactSwitch::Time;
  //! [m/s] with contact sensing, between a switch before touchdown and the touchdown the contact controller's push
  //! along the normal (its u0, which has nothing to press on yet) is replaced by a servo of the fingertip's normal
  //! speed to this value (sensed_contact.hpp); 0 (the default): u0 pushes, as at the fixed switch.
  Scalar approach_speed = 0;

  // ---- both designs
  //! How free_phase.r, qf and contact_phase.r1, r2, qf are read (design_weights()).
  WeightScaling weight_scaling = WeightScaling::FingerScaled;
  //! The contact design's discrete model (Theorem 2): the paper's explicit Euler (eq. 20) or the exact ZOH.
  Discretisation contact_discretisation = Discretisation::ExplicitEuler;
  StabilityCheck stability_check = StabilityCheck::Warn;

  // ---- success: what counts as a tap, whatever the solvers' statuses say (TaskOutcome)
  //! The force held: |lambda(t_final) - lambda target| at most this [N] (target: lambda_ref, else lambda0).
  Scalar success_lambda_tolerance = 0.01;
  //! The posture held: every |theta_i(t_final) - theta0_i| at most this [rad] (YAML: degrees).
  Scalar success_posture_tolerance = 0.5 * 3.14159265358979323846 / 180;

  //! The force the contact phase is meant to hold [N]: lambda_ref, or lambda0 without one.
  Scalar lambda_target() const { return lambda_ref ? *lambda_ref : lambda0; }
  //! The force vector (lambda_n, lambda_t) [N] the contact phase holds with friction: lambda_target() at force_angle.
  //! The vector form (force_vector) as given when there is one.
  Vec2 force_target() const {
    if (force_vector) return *force_vector;
    return Vec2(lambda_target() * std::cos(force_angle), lambda_target() * std::sin(force_angle));
  }
  //! The force reference as a vector f [N]: force_vector = f, lambda_ref = |f|, force_angle = atan2(f_t, f_n).
  void set_force_vector(const Vec2& f) {
    force_vector = f;
    lambda_ref = f.norm();
    force_angle = std::atan2(f[1], f[0]);
  }

  int dof() const { return chain.dof(); }

  //! This finger's and task's scales and their ratios to the paper's (FingerScales).
  FingerScales finger_scales() const;

  //! The weights the designs use. Absolute: as given. FingerScaled: a weight w on a quantity q in a running cost
  //! 1/2 int w q^2 dt is read per unit of the scale q_s of q and the time scale T (w = w_paper q_s,paper^2 T_paper /
  //! (q_s^2 T)), so that the terms keep their balance on another finger:
  //!   torques (free_phase.r, contact_phase.r2), scale I/T^2: x rT^3 / rI^2 (for a geometrically similar finger
  //!   the free phase's optimal motion in joint angles is then the paper's);
  //!   the force error (contact_phase.r1), scale sqrt(lambda_ref x I/(L T^2)), the geometric mean of the task's
  //!   force (the same for every finger) and the finger's inertial force: x rL rT / rI;
  //!   the terminal Qf: angles as given, joint rates (scale 1/T) x rT^2,
  //! with rI, rL, rT the ratios of FingerScales. The paper's task (rI = rL = rT = 1) keeps eqs. 53-54 exactly.
  DesignWeights design_weights() const;
  int steps_total() const { return static_cast<int>(std::lround(t_final / dt)); }
  int step_of(Scalar t) const { return static_cast<int>(std::lround(t / dt)); }
  //! The actuator (actuator.time_constant, actuator.delay in control periods): the one place the task's keys
  //! become the engine's ActuatorParams.
  ActuatorParams actuator() const {
    ActuatorParams a;
    a.time_constant = actuator_time_constant;
    a.delay_steps = step_of(actuator_delay);
    return a;
  }
  //! actuator_delay in control periods (actuator().delay_steps).
  int actuator_delay_steps() const { return actuator().delay_steps; }

  //! The reference problem (docs/reference_problem.md) with lambda_ref = 0.1, which Fig. 4 needs.
  static TaskConfig paper();

  //! The paper's cost exactly as printed (eq. 54): no force reference.
  static TaskConfig paper_as_printed();

  //! The shipped defaults, which a task file's missing keys take: paper() with the contact design that
  //! carries over to fingers other than the paper's, the exact ZOH model (design.discretisation: zoh) and the
  //! torque weighted about u0 (contact_phase.torque_reference: equilibrium). With the paper's explicit Euler
  //! and eq. 54's weight on tau itself, fingers smaller than the paper's drift off theta0 in contact
  //! (cpp/tests/test_fingers.cpp). apps/paper.yaml gives the paper's two choices, so it is paper() exactly.
  static TaskConfig defaults();

  //! Throws InvalidArgument naming the field (with the YAML key where there is one).
  void validate() const;
};

}  // namespace finger_lq
