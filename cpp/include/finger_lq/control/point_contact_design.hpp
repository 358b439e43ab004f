#pragma once
//! The contact design of Theorem 2 for a point contact with friction (model/point_contact.hpp): the
//! fingertip held at its contact point (m = 2, the reduced state of the n = 3 finger is 2n - 2m = 2) and
//! a force-vector reference lambda_ref = (lambda_n, lambda_t) in R^2 in eq. 18's multiplier cost.
//!
//! The equilibrium is the desired force itself, lambda0 = f_ref, so eq. 17's u0 = C(theta0, 0) + G(theta0)
//! + J_Phi^T lambda0 = J^T (lambda_n n + lambda_t t) at rest without gravity: the torque that produces the
//! force vector. Everything else is Theorem 2 as for the line (eqs. 19-31, constrained_lq.hpp).
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/point_contact.hpp"

namespace finger_lq {

//! Theorem 2 at theta0 [rad] (n) with the fingertip pinned where it is, in the frame of the surface with
//! normal `normal`, linearised about lambda0 = force_ref [N] (lambda_n, lambda_t). `settings` are sized for
//! m = 2; an empty settings.lambda_ref becomes force_ref (the force the regulator holds).
template <int N>
ConstrainedLqDesign<N, 2> design_point_contact_lq(const Chain<N>& chain, const Vec2& normal,
                                                  const no_deduce<Vec<N>>& theta0, const Vec2& force_ref,
                                                  ConstrainedLqSettings settings) {
  detail::require_finite(force_ref, "design_point_contact_lq", "force_ref");
  const Constraint<2> contact = point_contact(normal, chain.fingertip(theta0));
  if (settings.lambda_ref.size() == 0) settings.lambda_ref = force_ref;
  return design_constrained_lq(chain, contact, theta0, force_ref, settings);
}

#define FINGER_LQ_POINT_CONTACT_DESIGN_INSTANTIATIONS(EXTERN, N)        \
  EXTERN template ConstrainedLqDesign<N, 2> design_point_contact_lq<N>( \
      const Chain<N>&, const Vec2&, const no_deduce<Vec<N>>&, const Vec2&, ConstrainedLqSettings);
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_POINT_CONTACT_DESIGN_INSTANTIATIONS(extern, 3)
FINGER_LQ_POINT_CONTACT_DESIGN_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
