#pragma once
// Contact sensing (issue 15, item 2): the contact controller for the surface where the fingertip touched.
//
// The planned contact design (contact_design_stage.hpp) is made at theta0 on the modelled surface. Its
// controller sees only xbar = V2^T (x - x0), the motion along the surface, never the gap to it: a surface
// nearer than modelled is touched under the iLQR law, which then presses towards theta0 through it; one
// farther is reached under the contact law's force-production torque u0, accelerating all the way. With
// contact_phase.switch: touchdown_or_time the task switches at the first control instant after a sensed
// touchdown (or at t_switch, if earlier), and there moves the contact law to the surface it sensed: the line
// through the touched fingertip with the modelled normal (the surface is where the fingertip met it), with
// theta0 projected onto that line. This must fit the control period (1 ms) in which the touchdown is sensed. A
// new Theorem 2 design there does not: its Riccati pass over the ~300 steps left takes ~1.3 ms on the paper's finger (best of 20,
// an idle core; 7 ms once on this shared machine), and its one-step steady-state law (~0.2 ms) does not hold the
// force with eq. 54's weights (no running state cost: the posture is held by the terminal weight alone; 0.15-0.45 N
// at 600 ms in the study's cases). So the planned design's time-indexed gains are kept (re-indexed: the task's step
// k uses the planned k - k_start, its first gain before the planned switch) and only its equilibrium moves, to
// (theta0', 0) and u0' of the linearisation at the sensed surface (eqs. 19-20): u = u0' - f_k - K_k (x - x0'),
// tens of microseconds (timings.json touchdown_design_s). The gains are those of theta0's design; a surface
// millimetres away changes the posture by a fraction of a degree, and the loop they close with it.
#include <chrono>

#include "contact_design_stage.hpp"
#include "finger_lq/control/constrained_lq.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! The rate of the approach servo's first-order speed error decay [1/s]: a 20 ms time constant, a few
//! control periods (1 ms) and short against the ~15-20 ms the fixed switch's u0 takes to reach the surface.
inline constexpr Scalar kApproachSpeedGain = 50;

//! The surface the fingertip touched at posture theta: the modelled line moved along its normal to the fingertip.
template <int N>
Constraint<1> sensed_surface(const TaskSetting<N>& s, const Vec<N>& theta) {
  const Scalar gap = s.surface.value(s.chain.fingertip(theta))[0];  // signed distance from the modelled line [m]
  return Constraint<1>::line(s.cfg.surface_normal, s.cfg.surface_offset + gap * s.cfg.surface_normal.norm());
}

//! The equilibrium (x0', u0') of the contact sensed at state x: the linearisation of eqs. 19-20 on sensed_surface,
//! at theta0 projected onto it (Gauss-Newton), with lambda0.
template <int N>
DaeLinearisation<N, 1> equilibrium_at_touchdown(const TaskSetting<N>& s, const Vec<state_dim(N)>& x) {
  const TaskConfig& cfg = s.cfg;
  LinearisationSettings ls = contact_lq_settings(s, 1, 0).linearisation;
  ls.projection = EquilibriumProjection::GaussNewton;
  const Vec<N> theta0 = cfg.theta0;
  return linearise_dae(s.chain, sensed_surface(s, Vec<N>(x.head(s.n))), theta0, Vec<1>(cfg.lambda0), ls);
}

//! The contact law's torque tau_lq with its push along the normal replaced by a servo of the fingertip's
//! normal speed to v: tau = tau_lq + J_Phi^T f, f such that the free fingertip's normal acceleration is
//! kApproachSpeedGain (v - Phidot): Phiddot = J_Phi M^-1 (tau - h) + n^T Jdot thetadot (eq. 6 seen through
//! Phi), so f = (a_target - Phiddot(tau_lq)) / (J_Phi M^-1 J_Phi^T). The motion along the surface stays the
//! contact law's (its J_Phi^T f part is the normal direction's).
template <int N>
Vec<N> approach_torque(const TaskSetting<N>& s, const Vec<state_dim(N)>& x, const Vec<N>& tau_lq, Scalar v) {
  const int n = s.n;
  const Vec<N> q = x.head(n), qd = x.tail(n);
  const Vec2 normal = s.surface.jacobian().row(0).transpose();
  const Vec<N> jphi = s.chain.jacobian(q).transpose() * normal;
  const auto lu = s.chain.mass_matrix(q).ldlt();
  const Vec<N> minv_jphi = lu.solve(jphi);
  const Scalar phidot = jphi.dot(qd);
  const Scalar drift = normal.dot(s.chain.jacobian_dot_times_velocity(q, qd));
  const Scalar phiddot = minv_jphi.dot(tau_lq - s.chain.nonlinear_effects(q, qd)) + drift;
  const Scalar f = (kApproachSpeedGain * (v - phidot) - phiddot) / jphi.dot(minv_jphi);
  return tau_lq + f * jphi;
}

//! The contact phase with sensing: the planned law until a touchdown is sensed, then its gains about the
//! equilibrium there.
template <int N>
class SensedContact {
 public:
  static constexpr int S = state_dim(N);

  SensedContact(const TaskSetting<N>& s, const ContactStage<N>& planned)
      : s_(s), planned_(planned), dx0_(Vec<S>::Zero(2 * s.n)), du0_(Vec<N>::Zero(s.n)) {}

  //! Whether a touchdown has been seen and the law redesigned for it.
  bool touched() const { return touched_; }

  //! Moves the contact law's equilibrium to the touchdown sensed at state x (once).
  void on_touchdown(const Vec<S>& x, int k) {
    if (touched_) return;
    const auto t0 = std::chrono::steady_clock::now();
    const DaeLinearisation<N, 1> lin = equilibrium_at_touchdown(s_, x);
    dx0_ = lin.x0 - planned_.controller.x0();
    du0_ = lin.u0 - planned_.controller.u0();
    touched_ = true;
    design_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    k_touch_ = k;
  }

  //! The contact torque at state x, step k (after the switch): u0' - f_k - K_k (x - x0') once touched.
  Vec<N> torque(const Vec<S>& x, int k) const {
    const int k_planned = k - planned_.k_start;
    if (touched_) return planned_.controller.compute(x - dx0_, k_planned) + du0_;
    const Vec<N> tau = planned_.controller.compute(x, k_planned);
    const Scalar v = s_.cfg.approach_speed;
    return v > 0 ? approach_torque(s_, x, tau, v) : tau;
  }

  //! The wall time of the equilibrium's move at the touchdown [s] (NaN before it).
  double design_seconds() const { return design_seconds_; }
  int touch_step() const { return k_touch_; }

 private:
  const TaskSetting<N>& s_;
  const ContactStage<N>& planned_;
  bool touched_ = false;
  Vec<S> dx0_;  // x0' - x0
  Vec<N> du0_;  // u0' - u0
  double design_seconds_ = std::numeric_limits<double>::quiet_NaN();
  int k_touch_ = -1;
};

}  // namespace finger_lq::detail
