#pragma once
//! A running penalty that keeps the free-phase trajectory on the free side of the surface.
//!
//! Not in the paper. The optimum of eq. 53 for the paper's task is a swing that passes up to
//! 2.3 mm through the surface between ~0.29 s and ~0.47 s before coming back to touch it at
//! 0.5 s: the cost of eq. 53 knows nothing of the surface, so in simulation the fingertip hits it
//! at ~0.29 s, before the planned switch. This term adds to the running cost of eq. 9
//!
//!   dt * w/2 * max(0, Phi(H(theta_k)) + margin_k)^2,   margin_k = margin * min(1, (t_N - t_k) / ramp),
//!
//! a one-sided quadratic on the distance to the surface: inactive while the fingertip is more
//! than margin_k on the free side, with a margin that shrinks linearly to zero over the last
//! `ramp` seconds so that the terminal target (on the surface) stays reachable. Its gradient in
//! theta is w s J_Phi^T (s the active violation, J_Phi = dPhi/dp J, eq. 2) and the solver uses
//! the Gauss-Newton Hessian w J_Phi^T J_Phi (the s d^2Phi/dtheta^2 term is dropped: it vanishes
//! at s = 0, where the penalty ends up). Only the first constraint row (a line) is used.
#include <algorithm>
#include <cmath>
#include <string>

#include "finger_lq/control/clearance_bound.hpp"
#include "finger_lq/control/running_penalty.hpp"
#include "finger_lq/control/surface_clearance_settings.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"

namespace finger_lq {

//! The penalty for a chain of N links and a state x = (theta, thetadot) of size 2n.
//! Allocation-free after construction (fixed-size N) and cheap: one fingertip and one Jacobian.
template <int N, int MC>
class SurfaceClearance final : public RunningPenalty<state_dim(N)> {
 public:
  static constexpr int NX = state_dim(N);
  using VecS = Vec<NX>;
  using MatSS = Mat<NX, NX>;

  //! `horizon` N steps of `dt` (the penalty's clock: t_k = k dt, t_N = N dt).
  SurfaceClearance(const Chain<N>& chain, const Constraint<MC>& surface, const SurfaceClearanceSettings& settings,
                   Scalar dt, int horizon)
      : chain_(chain),
        surface_(surface),
        settings_(settings),
        dt_(dt),
        horizon_(horizon),
        jphi_(Vec<N>::Zero(chain.dof())),
        bound_(chain, surface.jacobian().row(0).norm(), horizon) {
    settings_.validate("SurfaceClearance");
    detail::require(dt > 0 && std::isfinite(dt), "SurfaceClearance: dt must be > 0, got " + detail::fmt(dt));
    detail::require(horizon >= 1, "SurfaceClearance: horizon must be >= 1, got " + std::to_string(horizon));
  }

  const SurfaceClearanceSettings& settings() const { return settings_; }

  //! margin_k [m] at step k.
  Scalar margin(int k) const {
    const Scalar to_go = (horizon_ - k) * dt_;
    return settings_.margin * std::min<Scalar>(1, to_go / settings_.ramp);
  }

  //! The active violation s = max(0, Phi + margin_k) [m] at state x, step k.
  Scalar violation(const VecS& x, int k) const {
    const int n = chain_.dof();
    const Scalar phi = surface_.value(chain_.fingertip(x.head(n)))[0];
    return std::max<Scalar>(0, phi + margin(k));
  }

  //! w/2 s^2 (per second: the solver multiplies by dt, as eq. 9 does the running cost).
  Scalar value(const VecS& x, int k) const override {
    const Scalar s = remembered_violation(x, k);
    return Scalar(0.5) * settings_.weight * s * s;
  }

  //! Adds scale * gradient to g and scale * the Gauss-Newton Hessian to H (nx, nx x nx).
  void accumulate(const VecS& x, int k, Scalar scale, VecS& g, MatSS& H) const override;

 private:
  Chain<N> chain_;
  Constraint<MC> surface_;
  SurfaceClearanceSettings settings_;
  Scalar dt_;
  int horizon_;
  mutable Vec<N> jphi_;              // scratch: J_Phi^T
  mutable ClearanceBound<N> bound_;  // the last exact Phi + margin_k per node

  //! violation(x, k), but 0 without the fingertip where clearance_bound.hpp's bound proves Phi + margin_k < 0
  //! (the same value to the bit); else computed and remembered.
  Scalar remembered_violation(const VecS& x, int k) const {
    if (bound_.upper(x, k) < 0) return 0;
    const Scalar c = surface_.value(chain_.fingertip(x.head(chain_.dof())))[0] + margin(k);
    bound_.remember(x, k, c);
    return std::max<Scalar>(0, c);
  }
};

// SurfaceClearance: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int N, int MC>
auto SurfaceClearance<N, MC>::accumulate(const VecS& x, int k, Scalar scale, VecS& g, MatSS& H) const -> void {
  const int n = chain_.dof();
  const Scalar s = remembered_violation(x, k);
  if (s <= 0) return;
  const auto theta = x.head(n);
  // J_Phi^T = J^T (dPhi/dp)^T for the first constraint row (n)
  jphi_.noalias() = chain_.jacobian(theta).transpose() * surface_.jacobian().row(0).transpose();
  const Scalar w = scale * settings_.weight;
  g.head(n).noalias() += (w * s) * jphi_;
  jphi_ *= std::sqrt(w);  // H += v v^T with v = sqrt(w) J_Phi^T: symmetric to the last bit
  H.topLeftCorner(n, n).noalias() += jphi_ * jphi_.transpose();
}

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_CLEARANCE_INSTANTIATIONS(EXTERN, N) EXTERN template class SurfaceClearance<N, 1>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_CLEARANCE_INSTANTIATIONS(extern, 3)
FINGER_LQ_CLEARANCE_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
