#pragma once
//! A running penalty on the fingertip's approach speed near the surface: the free phase's soft landing.
//!
//! Not in the paper (issue 15, item 3). Eq. 53 plans the swing to the contact posture at rest at t_contact, but
//! a surface nearer than modelled is met on the way, at the plan's speed there. This term adds to the running
//! cost of eq. 9
//!
//!   dt * w/2 * sigma(Phi) * max(0, Phidot)^2,   Phidot = J_Phi(theta) thetadot,
//!   sigma(Phi) = clamp((Phi + 2 b) / b, 0, 1),
//!
//! a one-sided quadratic on the speed towards the surface (Phidot > 0 approaches it from the free side,
//! Phi < 0), whole within b of the surface and fading linearly to 0 at 2 b, so that the plan slows down before
//! it reaches the band where the real surface may lie. Its gradient is
//!   d/dtheta    = w/2 sigma' s^2 J_Phi^T + w sigma s dPhidot/dtheta,
//!   d/dthetadot = w sigma s J_Phi^T,
//! with s = max(0, Phidot) and dPhidot/dtheta_j = n^T sum_{i >= j} l_i phidot_i (-cos phi_i, -sin phi_i) (phi_i the
//! absolute link angles, phidot_i their rates). The solver uses the Gauss-Newton Hessian w sigma g g^T,
//! g = dPhidot/dx (the terms in s d^2Phidot/dx^2 and in sigma' vanish where the speed and the band's edge do).
//! Only the first constraint row (a line) is used.
#include <algorithm>
#include <cmath>

#include "finger_lq/control/landing_speed_settings.hpp"
#include "finger_lq/control/running_penalty.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"

namespace finger_lq {

//! The term for a chain of N links and a state x = (theta, thetadot) of size 2n. Allocation-free after
//! construction (fixed-size N): one set of link angles and one Jacobian per call.
template <int N, int MC>
class LandingSpeed final : public RunningPenalty<state_dim(N)> {
 public:
  static constexpr int NX = state_dim(N);
  using VecS = Vec<NX>;
  using MatSS = Mat<NX, NX>;

  LandingSpeed(const Chain<N>& chain, const Constraint<MC>& surface, const LandingSpeedSettings& settings)
      : chain_(chain), surface_(surface), settings_(settings), g_(VecS::Zero(2 * chain.dof())) {
    settings_.validate("LandingSpeed");
  }

  const LandingSpeedSettings& settings() const { return settings_; }

  //! The band's weight sigma(Phi) in [0, 1] at state x.
  Scalar gate(const VecS& x) const {
    const Scalar phi = surface_.value(chain_.fingertip(x.head(chain_.dof())))[0];
    return std::clamp<Scalar>((phi + 2 * settings_.band) / settings_.band, 0, 1);
  }

  //! The fingertip's speed towards the surface Phidot = J_Phi thetadot [m/s] at state x.
  Scalar normal_speed(const VecS& x) const {
    const int n = chain_.dof();
    return surface_.jacobian().row(0) * (chain_.jacobian(x.head(n)) * x.tail(n));
  }

  //! w/2 sigma s^2 (per second: the solver multiplies by dt, as eq. 9 does the running cost).
  Scalar value(const VecS& x, int) const override {
    const Scalar s = std::max<Scalar>(0, normal_speed(x));
    return Scalar(0.5) * settings_.weight * gate(x) * s * s;
  }

  //! Adds scale * gradient to g and scale * the Gauss-Newton Hessian to H (nx, nx x nx).
  void accumulate(const VecS& x, int k, Scalar scale, VecS& g, MatSS& H) const override;

 private:
  Chain<N> chain_;
  Constraint<MC> surface_;
  LandingSpeedSettings settings_;
  mutable VecS g_;  // scratch: dPhidot/dx
};

// LandingSpeed: member definitions, out of the class so that they are not inline: the extern template
// declarations below then keep other translation units from compiling them (config.hpp).

template <int N, int MC>
auto LandingSpeed<N, MC>::accumulate(const VecS& x, int, Scalar scale, VecS& g, MatSS& H) const -> void {
  const int n = chain_.dof();
  const Scalar s = std::max<Scalar>(0, normal_speed(x));
  if (s <= 0) return;
  const auto theta = x.head(n);
  const auto thetadot = x.tail(n);
  const Vec2 normal = surface_.jacobian().row(0).transpose();
  const Scalar phi = surface_.value(chain_.fingertip(theta))[0];
  const Scalar b = settings_.band;
  const Scalar sigma = std::clamp<Scalar>((phi + 2 * b) / b, 0, 1);
  const Scalar dsigma = (phi + 2 * b > 0 && phi + b < 0) ? 1 / b : 0;  // sigma' on the ramp, 0 off it
  if (sigma <= 0) return;
  const auto trig = chain_.link_trig(theta);
  // dPhidot/dtheta_j = n^T sum_{i >= j} l_i phidot_i (-cos phi_i, -sin phi_i), summed from the tip inwards.
  const auto& l = chain_.params().lengths;
  Scalar phidot = thetadot.sum();  // phidot_{n-1}: the last link's absolute rate
  Scalar acc = 0;
  for (int i = n - 1; i >= 0; --i) {
    acc += l[i] * phidot * -(normal.x() * trig.c[i] + normal.y() * trig.s[i]);
    g_[i] = acc;
    phidot -= thetadot[i];
  }
  // dPhidot/dthetadot = J_Phi^T = J^T n.
  g_.tail(n).noalias() = chain_.jacobian(trig).transpose() * normal;
  const Scalar w = scale * settings_.weight;
  g.noalias() += (w * sigma * s) * g_;
  const Vec<N> jphi = g_.tail(n);
  g.head(n).noalias() += (Scalar(0.5) * w * dsigma * s * s) * jphi;
  g_ *= std::sqrt(w * sigma);  // H += v v^T with v = sqrt(w sigma) g: symmetric to the last bit
  H.noalias() += g_ * g_.transpose();
}

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_LANDING_INSTANTIATIONS(EXTERN, N) EXTERN template class LandingSpeed<N, 1>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_LANDING_INSTANTIATIONS(extern, 3)
FINGER_LQ_LANDING_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
