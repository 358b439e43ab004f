#pragma once
//! The impact at touchdown and the projections onto the constraint manifold that keep a
//! contact simulation on it.
//!
//! Impact (rigid, frictionless, instantaneous): integrating eq. 4 over an impact of zero
//! duration leaves theta unchanged and gives M (thetadot+ - thetadot-) = -J_Phi^T P, with the
//! impulse P = integral of lambda dt [N s]. Newton's restitution law J_Phi thetadot+ =
//! -e J_Phi thetadot- then gives
//!   P = (1 + e) (J_Phi M^-1 J_Phi^T)^-1 J_Phi thetadot-,
//!   thetadot+ = thetadot- - M^-1 J_Phi^T P,
//! the plastic impact for e = 0. The same formula with e = 0 is the mass-weighted projection
//! of a velocity onto J_Phi thetadot = 0.
#include <Eigen/Cholesky>
#include <cmath>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq {

//! The velocity jump of an impact.
template <int N, int M = 1>
struct ImpactResult {
  JointVec<N> thetadot;     //!< thetadot+ [rad/s] (n); bounded for Dynamic sizes (fwd.hpp)
  ConstraintVec<M> impulse;  //!< P [N s] (m); > 0 presses on the surface
  Scalar energy_loss;  //!< T- - T+ = (1 - e^2)/2 (J_Phi thetadot-)^T S^-1 (J_Phi thetadot-) [J] >= 0
  bool ok;             //!< false if S = J_Phi M^-1 J_Phi^T is singular (nothing changed then)
};

namespace detail {
//! A fixed-size impact's result as the run-time-sized one (the dispatch of apply_impact below).
template <int N, int M, int N3, int M3>
ImpactResult<N, M> widened(const ImpactResult<N3, M3>& fixed) {
  ImpactResult<N, M> r;
  r.thetadot = fixed.thetadot;
  r.impulse = fixed.impulse;
  r.energy_loss = fixed.energy_loss;
  r.ok = fixed.ok;
  return r;
}
}  // namespace detail

//! Impact of the chain at posture theta with pre-impact velocity thetadot- on `constraint`,
//! restitution e in [0, 1] (0: plastic). Allocation-free (Dynamic sizes: bounded temporaries, fwd.hpp).
template <int N, int M>
ImpactResult<N, M> apply_impact(const Chain<N>& chain, const Constraint<M>& constraint, const VecIn<N>& theta,
                                const VecIn<N>& thetadot_minus, Scalar restitution = 0) {
  using MatMM = BoundedMat<M, M, max_constraints(M), max_constraints(M)>;
  if constexpr (N == Dynamic)
    if (const Chain<3>* c3 = chain.fixed_size_twin()) {  // n = 3: the fixed-size chain (Chain::fixed_size_twin)
      if constexpr (M == Dynamic)
        if (const Constraint<1>* k1 = constraint.fixed_size_twin1()) {  // and m = 1 fixed (Constraint's twin)
          return detail::widened<N, M>(
              apply_impact<3, 1>(*c3, *k1, Vec<3>(theta), Vec<3>(thetadot_minus), restitution));
        }
      return detail::widened<N, M>(
          apply_impact<3, M>(*c3, constraint, Vec<3>(theta), Vec<3>(thetadot_minus), restitution));
    }
  const ConstraintJointMat<M, N> JPhi = constraint_jacobian(chain, constraint, theta);
  const detail::InertiaLlt<N> llt(chain.mass_matrix(theta));
  const JointConstraintMat<N, M> Y = detail::solve_constraint_transpose<N, M>(llt, JPhi);  // M^-1 J_Phi^T (n x m)
  const MatMM S = JPhi * Y;                                                               // (m x m), SPD iff rank m
  const detail::SchurLdlt<M> ldlt(S);
  ImpactResult<N, M> r;
  const Scalar dmax = ldlt.vectorD().cwiseAbs().maxCoeff();
  r.ok = (ldlt.vectorD().minCoeff() > 1e-14 * dmax) && (dmax > 0);
  if (!r.ok) {
    r.thetadot = thetadot_minus;
    r.impulse.setZero(constraint.count());
    r.energy_loss = 0;
    return r;
  }
  const ConstraintVec<M> v_minus = JPhi * thetadot_minus;
  r.impulse = (1 + restitution) * ldlt.solve(v_minus);
  r.thetadot.noalias() = thetadot_minus - Y * r.impulse;  // no aliasing; for Dynamic sizes no heap temporary
  r.energy_loss = Scalar(0.5) * (1 - restitution * restitution) * v_minus.dot(ldlt.solve(v_minus));
  return r;
}

//! Result of the position projection onto Phi(H(theta)) = 0.
template <int N>
struct SurfaceProjection {
  JointVec<N> theta;  //!< projected joint angles [rad] (n); bounded for Dynamic sizes (fwd.hpp)
  Scalar residual;  //!< max |Phi_i| after the projection [m]
  int iterations;   //!< Gauss-Newton iterations used
  bool converged;   //!< residual <= tolerance
};

//! Gauss-Newton projection of theta onto the surface: theta <- theta - M^-1 J_Phi^T S^-1 Phi,
//! the correction of least kinetic-metric norm (M-weighted), until max |Phi| <= tolerance [m].
//! Allocation-free (Dynamic sizes: bounded temporaries, fwd.hpp).
template <int N, int M>
SurfaceProjection<N> project_onto_surface(const Chain<N>& chain, const Constraint<M>& constraint,
                                          const VecIn<N>& theta, Scalar tolerance, int max_iterations) {
  using MatMM = BoundedMat<M, M, max_constraints(M), max_constraints(M)>;
  SurfaceProjection<N> r;
  r.theta = theta;
  r.iterations = 0;
  ConstraintVec<M> phi = constraint.value(chain.fingertip(r.theta));
  r.residual = phi.cwiseAbs().maxCoeff();
  while (!(r.residual <= tolerance) && r.iterations < max_iterations) {
    const ConstraintJointMat<M, N> JPhi = constraint_jacobian(chain, constraint, r.theta);
    const detail::InertiaLlt<N> llt(chain.mass_matrix(r.theta));
    const JointConstraintMat<N, M> Y = detail::solve_constraint_transpose<N, M>(llt, JPhi);
    const MatMM S = JPhi * Y;
    r.theta -= Y * detail::SchurLdlt<M>(S).solve(phi);
    ++r.iterations;
    phi = constraint.value(chain.fingertip(r.theta));
    r.residual = phi.cwiseAbs().maxCoeff();
  }
  r.converged = r.residual <= tolerance;
  return r;
}

}  // namespace finger_lq
