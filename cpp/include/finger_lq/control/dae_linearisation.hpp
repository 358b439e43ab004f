#pragma once
//! Linearisation of the constrained DAE (eqs. 17, 19-20) at a constrained equilibrium (x0, lambda0):
//!   delta x_{k+1} = A delta x_k + B delta u_k + C delta lambda_k,   0 = D delta x_k,
//! with A = I + dt dF/dx, B = dt dF/du, C = dt dF/dlambda, D = dt [J_Phi, 0] (docs/reference_problem.md: D acts on the full
//! state), all from the model's analytic Jacobians, and u0 = C(theta0, 0) + G(theta0) + J_Phi^T lambda0.
//!
//! The paper's printed theta0 (theta3 = 37 deg) lies 0.09 mm off the surface (docs/reference_problem.md). An equilibrium
//! must satisfy Phi(H(theta0)) = 0, so `EquilibriumProjection::GaussNewton` moves a given theta0 onto the
//! constraint first: theta <- theta - J_Phi^T (J_Phi J_Phi^T)^-1 Phi(H(theta)), the minimum-norm Gauss-Newton
//! step, repeated until |Phi| <= projection_tolerance. The result records which theta0 was used.
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/singular_values.hpp"

namespace finger_lq {

//! What to do with a given equilibrium posture theta0 before linearising.
enum class EquilibriumProjection {
  None,        //!< linearise at theta0 as given (its residual Phi is reported)
  GaussNewton  //!< move theta0 onto Phi = 0 with minimum-norm Gauss-Newton steps first
};

inline const char* to_string(EquilibriumProjection p) {
  return p == EquilibriumProjection::None ? "none" : "gauss_newton";
}

//! Settings of the linearisation (eqs. 19-20).
struct LinearisationSettings {
  Scalar dt = 1e-3;                                                //!< time step Delta t [s], > 0
  EquilibriumProjection projection = EquilibriumProjection::None;  //!< what to do with theta0 first
  Scalar projection_tolerance = 1e-13;  //!< Gauss-Newton stops at max |Phi_i| <= this [m], > 0
  int projection_max_iterations = 50;   //!< Gauss-Newton iteration cap, >= 1
  //! Singular values of J_Phi below rank_tolerance * ||dPhi/dp|| * sum(l_i) count as zero (rank test).
  Scalar rank_tolerance = 1e-9;

  //! Throws InvalidArgument naming the field.
  void validate() const {
    const char* w = "LinearisationSettings";
    detail::require(std::isfinite(dt) && dt > 0, std::string(w) + ": dt must be finite and > 0, got " + detail::fmt(dt),
                    "dt");
    detail::require(std::isfinite(projection_tolerance) && projection_tolerance > 0,
                    std::string(w) + ": projection_tolerance must be > 0, got " + detail::fmt(projection_tolerance),
                    "projection_tolerance");
    detail::require(
        projection_max_iterations >= 1,
        std::string(w) + ": projection_max_iterations must be >= 1, got " + std::to_string(projection_max_iterations),
        "projection_max_iterations");
    detail::require(std::isfinite(rank_tolerance) && rank_tolerance > 0 && rank_tolerance < 1,
                    std::string(w) + ": rank_tolerance must lie in (0, 1), got " + detail::fmt(rank_tolerance),
                    "rank_tolerance");
  }
};

//! The linearised DAE (19)-(20) and the equilibrium it was taken at.
template <int N, int M>
struct DaeLinearisation {
  static constexpr int S = state_dim(N);
  Vec<N> theta_given;                                              //!< theta0 as given [rad] (n)
  Vec<M> phi_given;                                                //!< Phi(H(theta_given)) [m] (m)
  EquilibriumProjection projection = EquilibriumProjection::None;  //!< what was done with theta_given
  bool projected = false;            //!< true if theta0 differs from theta_given (Gauss-Newton was run)
  bool projection_converged = true;  //!< Gauss-Newton reached projection_tolerance (true if not run)
  int projection_iterations = 0;     //!< Gauss-Newton steps taken
  Vec<S> x0;                         //!< equilibrium state (theta0, 0) actually used [rad, rad/s] (2n)
  Vec<M> phi;                        //!< Phi(H(theta0)) at the theta0 used [m] (m)
  Vec<M> lambda0;                    //!< equilibrium multipliers [N] (m); > 0 presses
  Vec<N> u0;                         //!< equilibrium torque C(theta0,0) + G(theta0) + J_Phi^T lambda0 [N m] (n)
  Mat<M, N> J_Phi;                   //!< dPhi/dp J at theta0 [m/rad] (m x n)
  int jacobian_rank = 0;             //!< rank of J_Phi (= m, else NumericalError)
  Scalar dt = 0;                     //!< time step [s]
  Mat<S, S> F_x;                     //!< dF/dx of the continuous DAE (eq. 17) at the equilibrium (2n x 2n)
  Mat<S, N> F_u;                     //!< dF/du (2n x n)
  Mat<S, M> F_lambda;                //!< dF/dlambda (2n x m)
  Mat<S, S> A;                       //!< I + dt dF/dx (2n x 2n)
  Mat<S, N> B;                       //!< dt dF/du (2n x n)
  Mat<S, M> C;                       //!< dt dF/dlambda (2n x m)
  Mat<M, S> D;                       //!< dt [J_Phi, 0] (m x 2n)
};

namespace detail {
//! Numerical rank of J_Phi, relative to the largest value it can take, ||dPhi/dp|| * sum(l_i).
template <int N, int M>
int constraint_jacobian_rank(const Chain<N>& chain, const Constraint<M>& constraint, const Mat<M, N>& JPhi,
                             Scalar tol) {
  const Scalar scale = constraint.jacobian().norm() * chain.params().lengths.sum();
  return count_singular_values_above(JPhi, tol * scale);
}
}  // namespace detail

//! Result of `project_onto_constraint`.
template <int N>
struct ProjectionResult {
  Vec<N> theta;            //!< the projected posture [rad] (n)
  int iterations = 0;      //!< Gauss-Newton steps taken
  bool converged = false;  //!< max |Phi| <= tolerance reached
};

//! Moves theta onto Phi(H(theta)) = 0 by minimum-norm Gauss-Newton steps
//! theta <- theta - J_Phi^T (J_Phi J_Phi^T)^-1 Phi. Not converging is reported, not thrown;
//! a rank-deficient J_Phi on the way throws NumericalError naming the rank.
template <int N, int M>
ProjectionResult<N> project_onto_constraint(const Chain<N>& chain, const Constraint<M>& constraint,
                                            const no_deduce<Vec<N>>& theta, Scalar tolerance = 1e-13,
                                            int max_iterations = 50, Scalar rank_tolerance = 1e-9) {
  if (N == Dynamic) detail::require_size(theta.size(), chain.dof(), "project_onto_constraint", "theta");
  detail::require_finite(theta, "project_onto_constraint", "theta");
  ProjectionResult<N> out;
  out.theta = theta;
  for (int it = 0; it <= max_iterations; ++it) {
    const Vec<M> phi = constraint.value(chain.fingertip(out.theta));
    if (phi.cwiseAbs().maxCoeff() <= tolerance) {
      out.converged = true;
      return out;
    }
    if (it == max_iterations) break;
    const Mat<M, N> JPhi = constraint_jacobian(chain, constraint, out.theta);
    const int rank = detail::constraint_jacobian_rank(chain, constraint, JPhi, rank_tolerance);
    if (rank < constraint.count())
      throw NumericalError("project_onto_constraint: the constraint Jacobian dPhi/dp J must have rank m = " +
                               std::to_string(constraint.count()) + ", got rank " + std::to_string(rank),
                           "J_Phi", rank, constraint.count());
    const Mat<M, M> S = JPhi * JPhi.transpose();
    out.theta -= JPhi.transpose() * S.ldlt().solve(phi);
    out.iterations = it + 1;
  }
  return out;
}

//! Linearises the constrained DAE at (theta0, thetadot = 0, lambda0) (eqs. 19-20).
//! theta0 [rad] (n), lambda0 [N] (m). Throws NumericalError naming the rank if rank(dPhi/dp J) < m
//! at the theta0 used; InvalidArgument for wrong sizes, non-finite input or bad settings.
template <int N, int M>
DaeLinearisation<N, M> linearise_dae(const Chain<N>& chain, const Constraint<M>& constraint,
                                     const no_deduce<Vec<N>>& theta0, const no_deduce<Vec<M>>& lambda0,
                                     const LinearisationSettings& settings = {}) {
  settings.validate();
  const char* w = "linearise_dae";
  const int n = chain.dof(), m = constraint.count();
  detail::require_size(theta0.size(), n, w, "theta0");
  detail::require_size(lambda0.size(), m, w, "lambda0");
  detail::require_finite(theta0, w, "theta0");
  detail::require_finite(lambda0, w, "lambda0");

  DaeLinearisation<N, M> lin;
  lin.theta_given = theta0;
  lin.phi_given = constraint.value(chain.fingertip(theta0));
  lin.projection = settings.projection;
  Vec<N> theta = theta0;
  if (settings.projection == EquilibriumProjection::GaussNewton) {
    const auto pr = project_onto_constraint(chain, constraint, theta0, settings.projection_tolerance,
                                            settings.projection_max_iterations, settings.rank_tolerance);
    theta = pr.theta;
    lin.projected = pr.iterations > 0;
    lin.projection_converged = pr.converged;
    lin.projection_iterations = pr.iterations;
  }
  lin.J_Phi = constraint_jacobian(chain, constraint, theta);
  lin.jacobian_rank = detail::constraint_jacobian_rank(chain, constraint, lin.J_Phi, settings.rank_tolerance);
  if (lin.jacobian_rank < m)
    throw NumericalError(std::string(w) + ": the constraint Jacobian dPhi/dp J must have rank m = " +
                             std::to_string(m) + " at the equilibrium, got rank " + std::to_string(lin.jacobian_rank),
                         "J_Phi", lin.jacobian_rank, m);
  lin.phi = constraint.value(chain.fingertip(theta));
  lin.lambda0 = lambda0;
  lin.dt = settings.dt;
  lin.x0.setZero(2 * n);
  lin.x0.head(n) = theta;
  const Vec<N> zero_n = Vec<N>::Zero(n);
  lin.u0 = chain.nonlinear_effects(theta, zero_n) + lin.J_Phi.transpose() * lambda0;  // equilibrium torque

  constrained_dynamics(chain, constraint, lin.x0, lin.u0, lambda0, &lin.F_x, &lin.F_u,
                       &lin.F_lambda);  // eq. 17 at (x0, u0, lambda0)
  const Scalar dt = settings.dt;
  lin.A = Mat<state_dim(N), state_dim(N)>::Identity(2 * n, 2 * n) + dt * lin.F_x;
  lin.B = dt * lin.F_u;
  lin.C = dt * lin.F_lambda;
  lin.D.setZero(m, 2 * n);
  lin.D.leftCols(n) = dt * lin.J_Phi;
  return lin;
}

// Explicit instantiations for (n, m) = (3, 1), (Dynamic, 1) and (Dynamic, Dynamic), the last for the
// Python bindings: declared extern here, defined once in the library (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_LINEARISATION_INSTANTIATIONS(EXTERN, N, M)                                                     \
  EXTERN template DaeLinearisation<N, M> linearise_dae<N, M>(const Chain<N>&, const Constraint<M>&,              \
                                                             const no_deduce<Vec<N>>&, const no_deduce<Vec<M>>&, \
                                                             const LinearisationSettings&);
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_LINEARISATION_INSTANTIATIONS(extern, 3, 1)
FINGER_LQ_LINEARISATION_INSTANTIATIONS(extern, 3, 2)
FINGER_LQ_LINEARISATION_INSTANTIATIONS(extern, Dynamic, 1)
FINGER_LQ_LINEARISATION_INSTANTIATIONS(extern, Dynamic, 2)
FINGER_LQ_LINEARISATION_INSTANTIATIONS(extern, Dynamic, Dynamic)
#endif

}  // namespace finger_lq
