#pragma once
//! A point contact with friction on the surface line: the surface's frame, the force vector and the
//! Coulomb cone.
//!
//! Frame: the unit normal n (pointing out of the free side, as Constraint::line: Phi = n . p - offset < 0
//! is free) and the tangent t = (-n_y, n_x), n turned by +90 deg. Once touched, the fingertip is held at
//! the contact point p_c by the two constraints Phi(p) = [n^T; t^T] (p - p_c) = 0 (m = 2), so the two
//! multipliers are the force components in this frame, lambda = (lambda_n, lambda_t), and the force the
//! fingertip applies on the surface is f = lambda_n n + lambda_t t = (dPhi/dp)^T lambda (eq. 5). At rest
//! without gravity the equilibrium torque of eq. 17 is then u0 = J^T f0.
//! Coulomb: the contact sticks while |lambda_t| <= mu lambda_n; the direction of the force is its angle
//! from the normal, atan2(lambda_t, lambda_n), positive towards t.
#include <cmath>
#include <limits>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/constraint.hpp"

namespace finger_lq {

//! The unit tangent t = (-n_y, n_x) / |n| of the surface frame for the normal n != 0.
inline Vec2 surface_tangent(const Vec2& normal) {
  const Scalar len = normal.norm();
  detail::require(len > 0 && std::isfinite(len), "surface_tangent: normal must be finite and non-zero", "normal");
  return Vec2(-normal.y(), normal.x()) / len;
}

//! The fingertip held at `point` in the surface frame: Phi(p) = [n^T; t^T] (p - point) (m = 2), so that
//! lambda = (lambda_n, lambda_t).
inline Constraint<2> point_contact(const Vec2& normal, const Vec2& point) {
  detail::require_finite(point, "point_contact", "point");
  const Vec2 t = surface_tangent(normal);
  Mat<2, 2> N;
  N.row(0) = Vec2(t.y(), -t.x()).transpose();  // the unit normal, (n_x, n_y) / |n|
  N.row(1) = t.transpose();
  return Constraint<2>(N, N * point);
}

//! The force vector (lambda_n, lambda_t) [N] of magnitude `magnitude` [N] at `angle` [rad] from the normal.
inline Vec2 force_from_direction(Scalar magnitude, Scalar angle) {
  return Vec2(magnitude * std::cos(angle), magnitude * std::sin(angle));
}

//! The force's angle from the normal [rad], atan2(lambda_t, lambda_n), in (-pi, pi].
inline Scalar force_direction(const Vec2& lambda) { return std::atan2(lambda[1], lambda[0]); }

//! How much of the friction cone the force uses, |lambda_t| / (mu lambda_n): <= 1 inside the cone. A purely
//! normal force that does not pull (lambda_t = 0, lambda_n >= 0) uses none of it (0, for any mu); any other
//! force without mu lambda_n > 0 (pulling, or tangential with mu = 0) is outside it: +inf.
inline Scalar cone_ratio(const Vec2& lambda, Scalar mu) {
  const Scalar t = std::abs(lambda[1]), cap = mu * lambda[0];
  if (t == 0 && lambda[0] >= 0) return 0;
  if (!(cap > 0)) return std::numeric_limits<Scalar>::infinity();
  return t / cap;
}

}  // namespace finger_lq
