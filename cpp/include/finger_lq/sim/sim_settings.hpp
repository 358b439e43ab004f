#pragma once
//! Settings of the hybrid contact-transition simulator (HybridSimulator), with documented
//! defaults and validate().
#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! How the contact holds once it is established.
enum class ContactModel {
  //! The paper's model (eqs. 3-5): once in contact the fingertip stays on the surface, whatever
  //! the sign of lambda. A pulling lambda (< 0) is flagged in every sample where it occurs.
  Bilateral = 0,
  //! A real surface: when lambda would become negative (the finger pulls on the surface) the
  //! fingertip lifts off, free motion resumes, and a later touchdown is detected again.
  Unilateral = 1,
};

//! Every contact model, the default first (the order task files and their messages list them in).
//! Their names are to_string's, written once: the task files (surface.contact) use them. Python's
//! ContactModel has its own, capitalised member names (Bilateral, Unilateral).
inline constexpr ContactModel kContactModels[] = {ContactModel::Bilateral, ContactModel::Unilateral};

inline const char* to_string(ContactModel m) { return m == ContactModel::Bilateral ? "bilateral" : "unilateral"; }

//! Settings of HybridSimulator. Times in [s], SI units throughout.
struct SimSettings {
  //! Control period dt [s]: the policy is evaluated at t_k = k dt and its torque held
  //! (zero-order hold) until t_{k+1}. The paper: 1 ms.
  Scalar dt = 1e-3;
  //! RK4 substeps per control period (>= 1): the integration step is h = dt / substeps.
  int substeps = 10;
  //! Final time [s], a whole number of control periods: K = t_final / dt steps, K + 1 samples.
  Scalar t_final = 0.6;
  //! Event time tolerance [s]: a touchdown (Phi crossing 0 from below) or a unilateral liftoff
  //! (lambda crossing 0 from above) inside a substep is bracketed by Illinois/bisection on the
  //! RK4 step from the substep start, until the bracket is no wider than this.
  Scalar event_tolerance = 1e-9;
  //! Coefficient of restitution e in [0, 1] of the impact: J_Phi thetadot+ = -e J_Phi thetadot-.
  //! 0 (the default) is a plastic impact: the normal velocity is removed and contact begins.
  Scalar restitution = 0;
  //! Approach speeds J_Phi thetadot- [m/s] below this are treated as plastic even when e > 0,
  //! so a bouncing fingertip comes to rest after finitely many impacts (no Zeno sequence).
  Scalar min_bounce_velocity = 1e-3;
  //! Bilateral (the paper) or unilateral contact.
  ContactModel contact_model = ContactModel::Bilateral;
  //! Baumgarte stabilisation rate alpha [1/s] of the constraint drift, used in every RK4 stage
  //! of the contact phase: lambda is solved for Phi_ddot = -2 alpha Phidot - alpha^2 Phi
  //! (critically damped drift, time constant 1/alpha). 0 turns it off. It must stay well
  //! inside RK4's stability region: alpha h <= 1 is checked.
  Scalar baumgarte_alpha = 100;
  //! After every contact substep, project theta onto Phi = 0 (Gauss-Newton, mass-weighted
  //! minimum-norm correction) and thetadot onto J_Phi thetadot = 0 (the plastic impulse). With
  //! it |Phi| stays at round-off; without it Baumgarte alone bounds the drift.
  bool project = true;
  //! Tolerance |Phi| [m] of the position projection (and of a touchdown's projection).
  Scalar projection_tolerance = 1e-13;
  //! Gauss-Newton iterations allowed for the position projection (quadratic convergence: 2-3 suffice).
  int projection_max_iterations = 10;
  //! Most iterations of the event locator (each is one RK4 step); 200 halvings cover any bracket.
  int event_max_iterations = 200;
  //! Capacity of the event list (touchdowns and liftoffs), reserved before the run so the step
  //! loop never allocates. Exceeding it stops the run with SimStatus::TooManyEvents.
  int max_events = 64;
  //! Start on the surface: x0 must satisfy |Phi| <= start_contact_tolerance; it is projected
  //! onto Phi = 0, J_Phi thetadot = 0 and the run begins in the contact phase. Otherwise (the
  //! default) x0 must be strictly on the free side, Phi(x0) < 0.
  bool start_in_contact = false;
  //! Largest |Phi(x0)| [m] accepted with start_in_contact.
  Scalar start_contact_tolerance = 1e-6;

  //! Number of control steps K = t_final / dt (call after validate()).
  int steps() const { return static_cast<int>(std::llround(t_final / dt)); }
  //! RK4 substep h = dt / substeps [s].
  Scalar substep() const { return dt / substeps; }

  //! Throws InvalidArgument naming the field, what was expected and what came.
  void validate() const;
};

}  // namespace finger_lq
