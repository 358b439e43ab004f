#pragma once
//! Theorem 2's prediction: the trajectory its law gives on the linear model it was designed on, and the cost
//! (eq. 18 discretised, in full coordinates) of any trajectory. For analysis and tests, at design time (both
//! allocate); the real-time law is ConstrainedLqController.
//!
//! The rollout, from xbar_0 = V2^T (x_start - x0), for k = 0..N-1:
//!   delta u_k = -Kx_k xbar_k - feedforward_k                  (eq. 24)
//!   lambda_k  = lambda0 + Dbar xbar_k + Ebar delta u_k         (eq. 22)
//!   xbar_k+1  = Abar xbar_k + Bbar delta u_k                   (eq. 21)
//! and x_k = x0 + W2 xbar_k, u_k = u0 + delta u_k. Its cost equals the design's predicted_cost(x_start)
//! (the value function 1/2 xbar^T S_0 xbar + v_0^T xbar + c_0) up to round-off, and the controls are the
//! minimiser of the same quadratic program over delta u_0..N-1 (python/tests/test_constrained_lq_rollout.py
//! checks both against a dense solve).
#include "finger_lq/control/constrained_lq.hpp"

namespace finger_lq {

//! A trajectory of the constrained linear model, rows indexed by the step k.
struct ConstrainedLqRollout {
  MatX x;       //!< x_k = x0 + W2 xbar_k, k = 0..N ((N+1) x 2n); x_0 is x_start projected onto the manifold
  MatX xbar;    //!< reduced states xbar_k, k = 0..N ((N+1) x nr)
  MatX lambda;  //!< multipliers lambda_k of eq. 22, k = 0..N-1 (N x m) [N]
  MatX u;       //!< controls u_k = u0 + delta u_k, k = 0..N-1 (N x n) [N m]
  Scalar cost = 0;  //!< trajectory_cost of (x, lambda, u)
};

//! The rollout above from the pieces of a design (the non-template core of rollout()).
ConstrainedLqRollout rollout_constrained_lq(const DaeRealisation& re, const RiccatiSequence& riccati,
                                            const ConstrainedLqSettings& settings, const ReducedCost& cost,
                                            const VecX& x0, const VecX& u0, const VecX& lambda0,
                                            const VecX& x_start);

//! 1/2 (x_N - x*)^T Qf (x_N - x*) + 1/2 sum_{k<N} (x_k - x_ref)^T Q (..) + (lambda_k - lambda_ref)^T P (..)
//! + (u_k - u_ref)^T R (..), the settings' weights and references (u_ref = u0 with u_ref_at_equilibrium;
//! an empty reference is 0, x* = cost.x_star). x: (N+1) x 2n, lambda: N x m, u: N x n; any trajectory, not
//! only the model's. Throws InvalidArgument naming the argument whose shape is wrong.
Scalar constrained_lq_trajectory_cost(const ConstrainedLqSettings& settings, const ReducedCost& cost,
                                      const VecX& u0, const MatX& x, const MatX& lambda, const MatX& u);

//! Theorem 2's predicted trajectory from the full state x_start (2n).
template <int N, int M>
ConstrainedLqRollout rollout(const ConstrainedLqDesign<N, M>& design, const VecX& x_start) {
  const auto& lin = design.linearisation;
  return rollout_constrained_lq(design.realisation, design.riccati, design.settings, design.cost, VecX(lin.x0),
                                VecX(lin.u0), VecX(lin.lambda0), x_start);
}

//! The design's cost of a trajectory (constrained_lq_trajectory_cost with the design's weights).
template <int N, int M>
Scalar trajectory_cost(const ConstrainedLqDesign<N, M>& design, const MatX& x, const MatX& lambda, const MatX& u) {
  return constrained_lq_trajectory_cost(design.settings, design.cost, VecX(design.linearisation.u0), x, lambda, u);
}

}  // namespace finger_lq
