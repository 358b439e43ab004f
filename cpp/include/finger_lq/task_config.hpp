#pragma once
//! The tapping task of section IV as data: the finger, the surface, the start, the timing and
//! both controllers' costs. SI units and radians; the YAML loader converts `_deg` keys.
//! `TaskConfig::paper()` is the reference problem of docs/reference_problem.md with the force reference that
//! Fig. 4 needs; `paper_as_printed()` uses the printed cost of eq. 54 (no force reference).
#include <cmath>
#include <optional>
#include <string>

#include "finger_lq/control/ilqr_settings.hpp"
#include "finger_lq/control/surface_clearance_settings.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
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

//! The presets TaskConfig::model_preset names (model.preset in task files), written once; the default first.
inline constexpr const char* kModelPresetPaper = "paper";      //!< ChainParams::paper()
inline constexpr const char* kModelPresetUniform = "uniform";  //!< ChainParams::uniform(n)
inline constexpr const char* kModelPresets[] = {kModelPresetPaper, kModelPresetUniform};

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

  // ---- contact phase (Theorem 2, eq. 54)
  VecX theta0;                             //!< constrained equilibrium [rad] (n); paper: (60, 30, 36.8699) deg
  bool project_theta0 = false;             //!< project theta0 onto Phi = 0 before linearising
  Scalar lambda0 = 0.1;                    //!< equilibrium multiplier [N]
  Scalar contact_r1 = 1e-3;                //!< multiplier weight r1 (P = dt r1)
  Scalar contact_r2 = 1e-4;                //!< torque weight r2 (R = dt r2)
  Scalar contact_qf = 1;                   //!< terminal weight Qf = qf I
  std::optional<Scalar> lambda_ref = 0.1;  //!< force reference [N]; none = the printed cost of eq. 54
  ContactHorizon contact_horizon = ContactHorizon::SwitchToEnd;

  // ---- success: what counts as a tap, whatever the solvers' statuses say (TaskOutcome)
  //! The force held: |lambda(t_final) - lambda target| at most this [N] (target: lambda_ref, else lambda0).
  Scalar success_lambda_tolerance = 0.01;
  //! The posture held: every |theta_i(t_final) - theta0_i| at most this [rad] (YAML: degrees).
  Scalar success_posture_tolerance = 0.5 * 3.14159265358979323846 / 180;

  //! The force the contact phase is meant to hold [N]: lambda_ref, or lambda0 without one.
  Scalar lambda_target() const { return lambda_ref ? *lambda_ref : lambda0; }

  int dof() const { return chain.dof(); }
  int steps_total() const { return static_cast<int>(std::lround(t_final / dt)); }
  int step_of(Scalar t) const { return static_cast<int>(std::lround(t / dt)); }

  //! The reference problem (docs/reference_problem.md) with lambda_ref = 0.1, which Fig. 4 needs.
  static TaskConfig paper();

  //! The paper's cost exactly as printed (eq. 54): no force reference.
  static TaskConfig paper_as_printed();

  //! Throws InvalidArgument naming the field (with the YAML key where there is one).
  void validate() const;
};

}  // namespace finger_lq
