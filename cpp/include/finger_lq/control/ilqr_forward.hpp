#pragma once
//! The iLQR's forward passes over the horizon (IlqrSolver members; ilqr.hpp includes this file, and
//! declares them): the nominal's open-loop rollout, the feedback rollout of the line search (robust,
//! ddp) and paper mode's step on the linearised system followed by its open-loop rollout (eqs. 8, 10).
//! Every rollout writes A_k, B_k (eq. 8) of the trajectory it computes into the workspace (the feedback
//! rollout when asked: the line search asks on its first trial only).
#include <cmath>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/small_product.hpp"

namespace finger_lq {

template <class Model>
auto IlqrSolver<Model>::rollout_nominal(const VecS& x0) -> Scalar {
  Workspace& w = ws_;
  result_.x[k0_] = x0;
  Scalar J = 0;
  for (int k = k0_; k < N_; ++k) {
    model_.step(result_.x[k], result_.u[k], dt_, result_.x[k + 1], &w.A[k], &w.B[k]);
    J += running(result_.x[k], result_.u[k], k);
  }
  w.derivatives_current = true;
  return J + cost_.terminal(result_.x[N_]);
}

template <class Model>
auto IlqrSolver<Model>::linearize() -> void {
  for (int k = k0_; k < N_; ++k) model_.step(result_.x[k], result_.u[k], dt_, ws_.tmp_s, &ws_.A[k], &ws_.B[k]);
  ws_.derivatives_current = true;
}

template <class Model>
auto IlqrSolver<Model>::rollout_feedback(const VecS& x0, Scalar alpha, bool derivatives) -> Scalar {
  Workspace& w = ws_;
  // A_k, B_k now belong to the candidate (or, without derivatives, to an earlier one), not the nominal.
  w.derivatives_current = false;
  w.candidate_derivatives = derivatives;
  w.x_new[k0_] = x0;
  Scalar J = 0;
  for (int k = k0_; k < N_; ++k) {
    w.tmp_s = w.x_new[k] - result_.x[k];
    w.u_new[k] = result_.u[k] + alpha * result_.k[k];
    detail::mul_sub(w.u_new[k], result_.K[k], w.tmp_s);  // small_product.hpp: fixed-size kernels for n = 3
    if (has_bounds_) w.u_new[k] = clamp(w.u_new[k]);
    model_.step(w.x_new[k], w.u_new[k], dt_, w.x_new[k + 1], derivatives ? &w.A[k] : nullptr,
                derivatives ? &w.B[k] : nullptr);
    J += running(w.x_new[k], w.u_new[k], k);
    if (!std::isfinite(J)) return J;
  }
  return J + cost_.terminal(w.x_new[N_]);
}

template <class Model>
auto IlqrSolver<Model>::forward_paper(const VecS& x0) -> Scalar {
  Workspace& w = ws_;
  w.dx[k0_].setZero();
  Scalar pred = 0;  // change of the quadratic model, J_lin(du) - J(0)
  for (int k = k0_; k < N_; ++k) {
    w.du = result_.k[k];
    w.du.noalias() -= result_.K[k] * w.dx[k];
    w.u_new[k] = result_.u[k] + w.du;
    // Operands evaluated into workspace vectors (w.gs, w.gr are free here) and the quadratic forms by
    // detail::quadratic_form: for Dynamic sizes no heap temporary (issue 17); for fixed ones the same numbers.
    w.gs = result_.x[k] - cost_.x_ref;
    w.gr = result_.u[k] - cost_.u_ref;
    w.tmp_s.noalias() = cost_.Q * w.gs;
    w.tmp_u.noalias() = cost_.R * w.gr;
    pred += dt_ * (w.tmp_s.dot(w.dx[k]) + Scalar(0.5) * detail::quadratic_form(cost_.Q, w.dx[k]) +
                   w.tmp_u.dot(w.du) + Scalar(0.5) * detail::quadratic_form(cost_.R, w.du));
    if (penalty_derivatives(result_.x[k], k))
      pred += w.pg.dot(w.dx[k]) + Scalar(0.5) * detail::quadratic_form(w.pH, w.dx[k]);
    w.dx[k + 1].noalias() = w.A[k] * w.dx[k];
    w.dx[k + 1].noalias() += w.B[k] * w.du;
  }
  w.gs = result_.x[N_] - cost_.x_target;
  w.tmp_s.noalias() = cost_.Qf * w.gs;
  pred += w.tmp_s.dot(w.dx[N_]) + Scalar(0.5) * detail::quadratic_form(cost_.Qf, w.dx[N_]);
  w.expected = -pred;
  // The open-loop rollout writes the new nominal's A_k, B_k (as rollout_feedback does); the
  // linearised propagation above was the last use of the old ones.
  w.derivatives_current = false;
  w.x_new[k0_] = x0;
  Scalar J = 0;
  for (int k = k0_; k < N_; ++k) {
    model_.step(w.x_new[k], w.u_new[k], dt_, w.x_new[k + 1], &w.A[k], &w.B[k]);
    J += running(w.x_new[k], w.u_new[k], k);
  }
  return J + cost_.terminal(w.x_new[N_]);
}

}  // namespace finger_lq
