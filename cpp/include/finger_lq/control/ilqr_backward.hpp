#pragma once
//! The iLQR's backward passes over the horizon (IlqrSolver members; ilqr.hpp includes this file, and
//! declares them): the costate pass that gives the gradient dJ/du_k of the stopping test, Theorem 1's
//! recursion (eqs. 11-16, paper mode) and the regularised Gauss-Newton / DDP pass (Tassa 2012; robust
//! and ddp modes). Each writes the gains K_k, k_k into the result and its scratch into the workspace.
#include <algorithm>
#include <cmath>
#include <limits>

#include "finger_lq/control/euler_blocks.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/small_product.hpp"

namespace finger_lq {

template <class Model>
auto IlqrSolver<Model>::adjoint_gradient() -> void {
  begin_costate();
  for (int k = N_ - 1; k >= k0_; --k) costate_node(k, ws_.A[k], ws_.B[k], penalty_derivatives(result_.x[k], k));
  end_costate();
}

template <class Model>
auto IlqrSolver<Model>::begin_costate() -> void {
  ws_.tmp_s = result_.x[N_] - cost_.x_target;  // evaluated first (Dynamic: else a heap temporary), as costate_node
  ws_.p.noalias() = cost_.Qf * ws_.tmp_s;
  ws_.gmax = ws_.gscale = 0;
}

template <class Model>
auto IlqrSolver<Model>::begin_backward() -> void {
  ws_.Vxx = cost_.Qf;  // S_N (eq. 16)
  begin_costate();
  ws_.Vx = ws_.p;  // v_N = Qf (x_N - x*) (eq. 16): the costate's p_N, computed once for both
}

template <class Model>
auto IlqrSolver<Model>::costate_node(int k, const MatSS& A, const MatSU& B, bool penalty) -> void {
  Workspace& w = ws_;
  costate_products(A, B);
  w.tmp_u = result_.u[k] - cost_.u_ref;  // evaluated first: for Dynamic sizes a product's operand expression
  w.gr.noalias() = dt_ * (cost_.R * w.tmp_u);  // would be a heap temporary (issue 17); the same numbers
  w.gscale = std::max({w.gscale, w.gu.template lpNorm<Eigen::Infinity>(), w.gr.template lpNorm<Eigen::Infinity>()});
  w.gu += w.gr;
  if (has_bounds_) {
    // Projected gradient: a component held at a bound and pushing outward is stationary (KKT).
    for (int i = 0; i < nu_; ++i)
      if ((result_.u[k][i] <= lower_[i] && w.gu[i] > 0) || (result_.u[k][i] >= upper_[i] && w.gu[i] < 0)) w.gu[i] = 0;
  }
  w.gmax = std::max(w.gmax, w.gu.template lpNorm<Eigen::Infinity>());
  w.p = w.gs;
  if (!q_zero_) {
    w.tmp_s = result_.x[k] - cost_.x_ref;  // as tmp_u above
    detail::mul_add(w.p, w.dtQ, w.tmp_s);
  }
  if (penalty) w.p += w.pg;
}

template <class Model>
auto IlqrSolver<Model>::costate_products(const MatSS& A, const MatSU& B) -> void {
  Workspace& w = ws_;
  if constexpr (kEulerBlocks) {
    detail::EulerBlocks<NX, NU>(A, B).costate(w.p, w.gu, w.gs);
    return;
  } else if constexpr (kRunTimeEulerBlocks) {
    if (nu_ == 3 && nx_ == 6) {  // the fixed-size kernels on maps of the run-time-sized storage
      using detail::fixed_view;
      detail::EulerBlocks<6, 3>(fixed_view<6, 6>(A), fixed_view<6, 3>(B))
          .costate(fixed_view<6, 1>(w.p), Eigen::Map<Vec<3>>(w.gu.data()), Eigen::Map<Vec<6>>(w.gs.data()));
      return;
    }
  }
  detail::mul_set(w.gu, B.transpose(), w.p);
  detail::mul_set(w.gs, A.transpose(), w.p);
}

template <class Model>
auto IlqrSolver<Model>::q_products(const MatSS& A, const MatSU& B, bool joseph) -> void {
  Workspace& w = ws_;
  if constexpr (kEulerBlocks) {
    // w.Acl: scratch here, until the Joseph form's value update writes it.
    detail::EulerBlocks<NX, NU>(A, B).q_products(w.Vx, w.Vxx, w.Qx, w.Qu, w.SA, w.SB, w.Qxx, w.Qxu, w.Quu, w.Acl);
    if (joseph) w.Qxx.setZero();
    return;
  } else if constexpr (kRunTimeEulerBlocks) {
    if (nu_ == 3 && nx_ == 6) {  // as costate_products
      using detail::fixed_view;
      detail::EulerBlocks<6, 3>(fixed_view<6, 6>(A), fixed_view<6, 3>(B))
          .q_products(fixed_view<6, 1>(w.Vx), fixed_view<6, 6>(w.Vxx), Eigen::Map<Vec<6>>(w.Qx.data()),
                      Eigen::Map<Vec<3>>(w.Qu.data()), Eigen::Map<Mat<6, 6>>(w.SA.data()),
                      Eigen::Map<Mat<6, 3>>(w.SB.data()), Eigen::Map<Mat<6, 6>>(w.Qxx.data()),
                      Eigen::Map<Mat<6, 3>>(w.Qxu.data()), Eigen::Map<Mat<3, 3>>(w.Quu.data()),
                      Eigen::Map<Mat<6, 6>>(w.Acl.data()));
      if (joseph) w.Qxx.setZero();
      return;
    }
  }
  detail::mul_set(w.Qx, A.transpose(), w.Vx);
  detail::mul_set(w.Qu, B.transpose(), w.Vx);
  detail::mul_set(w.SA, w.Vxx, A);
  detail::mul_set(w.SB, w.Vxx, B);
  if (joseph)
    w.Qxx.setZero();
  else
    detail::mul_set(w.Qxx, A.transpose(), w.SA);
  detail::mul_set(w.Qxu, w.SA.transpose(), B);
  detail::mul_set(w.Quu, B.transpose(), w.SB);
}

template <class Model>
auto IlqrSolver<Model>::end_costate() -> void {
  Workspace& w = ws_;
  w.gradient_norm = w.gmax;
  w.relative_gradient = w.gmax == 0 ? 0 : (w.gscale > 0 ? w.gmax / w.gscale : std::numeric_limits<Scalar>::infinity());
}

template <class Model>
auto IlqrSolver<Model>::backward_paper() -> bool {
  Workspace& w = ws_;
  begin_backward();
  for (int k = N_ - 1; k >= k0_; --k) {
    const MatSS& A = w.A[k];
    const MatSU& B = w.B[k];
    const bool penalty = penalty_derivatives(result_.x[k], k);
    costate_node(k, A, B, penalty);
    w.SB.noalias() = w.Vxx * B;
    w.Quu.noalias() = B.transpose() * w.SB;
    w.Quu += dt_ * cost_.R;  // B^T S_{k+1} B + R (eqs. 11-13)
    if (!w.chol.compute(w.Quu)) return false;
    w.SA.noalias() = w.Vxx * A;
    w.Qux.noalias() = B.transpose() * w.SA;  // B^T S_{k+1} A
    result_.K[k] = w.Qux;
    w.chol.solve_in_place(result_.K[k]);                              // K (eq. 11)
    // Operands of products evaluated into workspace vectors first (w.tmp_u, w.gu, w.gs, w.Qxu are free
    // here): for Dynamic sizes Eigen would make each a heap temporary (issue 17); the same numbers.
    w.tmp_u = result_.u[k] - cost_.u_ref;
    w.du.noalias() = dt_ * (cost_.R * w.tmp_u);  // R u_k
    w.tmp_u.noalias() = B.transpose() * w.Vx;    // B^T v_{k+1}
    w.gu = w.tmp_u;
    w.tmp_u += w.du;
    result_.k[k] = -w.tmp_u;
    w.chol.solve_in_place(result_.k[k]);  // -K_v v_{k+1} - K_u u_k (eqs. 10, 12, 13)
    // v_k = (A - B K)^T v_{k+1} - K^T R u_k + Q x_k (eq. 15)
    w.tmp_s.noalias() = A.transpose() * w.Vx;
    w.tmp_s.noalias() -= result_.K[k].transpose() * w.gu;
    w.tmp_s.noalias() -= result_.K[k].transpose() * w.du;
    if constexpr (NX == Eigen::Dynamic) {
      w.gs = result_.x[k] - cost_.x_ref;
      w.Vx.noalias() = dt_ * (cost_.Q * w.gs);
      w.Vx += w.tmp_s;
    } else {
      w.Vx.noalias() = w.tmp_s + dt_ * (cost_.Q * (result_.x[k] - cost_.x_ref));
    }
    // S_k = A^T S_{k+1} (A - B K) + Q (eq. 14), symmetrised against round-off
    w.Qxx.noalias() = A.transpose() * w.SA;
    w.Qxu.noalias() = A.transpose() * w.SB;
    w.Qxx.noalias() -= w.Qxu * result_.K[k];
    w.Vxx = Scalar(0.5) * (w.Qxx + w.Qxx.transpose()) + dt_ * cost_.Q;
    if (penalty) {  // the penalty's share of Q x_k and Q (eqs. 14-15)
      w.Vx += w.pg;
      w.Vxx += w.pH;
    }
  }
  end_costate();
  return true;
}

template <class Model>
auto IlqrSolver<Model>::backward_ilqr(bool ddp, Scalar mu) -> bool {
  Workspace& w = ws_;
  const Scalar s = w.dtR.diagonal().maxCoeff();
  // Unregularised and unbounded, K = Q_uu^-1 Q_ux exactly, so K^T Q_uu = Q_ux^T and the value
  // update simplifies (Vx = Qx - K^T Qu, Vxx = Qxx - Qux^T K): two products fewer per node.
  const bool exact = mu == 0 && !has_bounds_;
  begin_backward();
  w.dV1 = w.dV2 = 0;
  for (int k = N_ - 1; k >= k0_; --k) {
    const MatSS& A = w.A[k];
    const MatSU& B = w.B[k];
    const bool penalty = penalty_derivatives(result_.x[k], k);
    costate_node(k, A, B, penalty);
    // Q-function derivatives (Tassa 2012, eq. 5; Gauss-Newton drops the f_xx terms). Q_ux is held
    // transposed (nx x nu): the value update's rank-nu products then read whole columns (Eigen
    // vectorises those), not rows of a transpose.
    const bool joseph = joseph_;
    q_products(A, B, joseph);
    if (!q_zero_) {
      w.tmp_s = result_.x[k] - cost_.x_ref;  // as in costate_node
      detail::mul_add(w.Qx, w.dtQ, w.tmp_s);
    }
    w.du = result_.u[k] - cost_.u_ref;
    detail::mul_add(w.Qu, w.dtR, w.du);
    if (!q_zero_) w.Qxx += w.dtQ;
    if (penalty) {
      w.Qx += w.pg;
      w.Qxx += w.pH;
    }
    w.Quu += w.dtR;
    if (ddp) {
      model_.second_order(result_.x[k], result_.u[k], dt_, w.Vx, w.Hxx, w.Hux);
      w.Qxx += w.Hxx;
      w.Qxu += w.Hux.transpose();
    }
    w.Quu_reg = w.Quu;
    w.Quu_reg.diagonal().array() += mu * s;
    MatUS& K = result_.K[k];
    VecU& kff = result_.k[k];
    if (has_bounds_) {
      // Control-limited DDP (Tassa, Mansard, Todorov, ICRA 2014): box QP on the step, warm
      // started from the previous feedforward; clamped rows get no feedback. See `full_box`.
      VecU& lo = w.box_lo;
      VecU& hi = w.box_hi;
      lo = lower_ - result_.u[k];
      hi = upper_ - result_.u[k];
      if (!settings_.full_box) {
        for (int i = 0; i < nu_; ++i) {
          lo[i] = lo[i] >= 0 ? Scalar(0) : -std::numeric_limits<Scalar>::infinity();
          hi[i] = hi[i] <= 0 ? Scalar(0) : std::numeric_limits<Scalar>::infinity();
        }
      }
      if (!w.box.solve(w.Quu_reg, w.Qu, lo, hi, kff)) return false;
      K = w.box.llt.solve(w.Qxu.transpose());
      for (int i = 0; i < nu_; ++i)
        if (!w.box.free[i]) K.row(i).setZero();
    } else {
      if (!w.chol.compute(w.Quu_reg)) return false;
      kff = -w.Qu;
      w.chol.solve_in_place(kff);
      K = w.Qxu.transpose();
      w.chol.solve_in_place(K);  // paper sign: u = u_k + k - K (x - x_k)
    }
    if (!kff.allFinite() || !K.allFinite()) return false;
    w.dV1 += kff.dot(w.Qu);
    detail::mul_set(w.tmp_u, w.Quu, kff);  // not a temporary inside the dot (Dynamic: the heap)
    w.dV2 += Scalar(0.5) * kff.dot(w.tmp_u);
    if (joseph) {
      // The same value function in Joseph form (Bierman, Factorization Methods for Discrete Sequential
      // Estimation, 1977): V_xx = (A - B K)^T V' (A - B K) + K^T dt R K + dt Q (+ penalty, + ddp's
      // H_xx - K^T H_ux - H_ux^T K), a sum of positive semi-definite terms for Gauss-Newton, equal to
      // eq. 11's form below for any K. Eq. 11 subtracts K^T Q_uu K from Q_xx: with cheap control and
      // a badly conditioned M(q) (the uniform 12-link chain: cond M ~ 3e4, dt R = 1e-7 against
      // |B^T V' B| ~ 1e7) the difference loses every digit, V_xx turns indefinite, a Q_uu upstream
      // fails to factor, and the mu it takes (~1e7) stalls the solve. Only after such a failure
      // (compute_direction), so that every problem that never fails keeps its round-off.
      w.Vx = w.Qx;  // tmp_u holds Q_uu k (above)
      w.Vx.noalias() -= K.transpose() * w.tmp_u;
      w.Vx.noalias() -= K.transpose() * w.Qu;
      w.Vx.noalias() += w.Qxu * kff;
      // Vxx = (A - B K)^T V' (A - B K) + K^T dtR K + extras (dtQ, penalty, ddp's Hxx - K^T Hux - Hux^T K)
      w.Acl = A;
      w.Acl.noalias() -= B * K;
      w.SA.noalias() -= w.SB * K;
      w.Qxx.noalias() += w.Acl.transpose() * w.SA;
      w.RK.noalias() = w.dtR * K;
      w.Qxx.noalias() += K.transpose() * w.RK;
      if (ddp) {
        w.Acl.noalias() = K.transpose() * w.Hux;
        w.Qxx -= w.Acl;
        w.Qxx -= w.Acl.transpose();
      }
      w.Vxx = Scalar(0.5) * (w.Qxx + w.Qxx.transpose());
      continue;
    }
    if (exact) {
      w.Vx = w.Qx;
      detail::mul_sub(w.Vx, K.transpose(), w.Qu);
      detail::mul_sub(w.Qxx, w.Qxu, K);
      detail::symmetric_part(w.Vxx, w.Qxx);
      continue;
    }
    // Value function (Tassa 2012, eq. 11) with Kt = -K.
    detail::mul_set(w.tmp_u, w.Quu, kff);
    w.Vx = w.Qx;
    detail::mul_sub(w.Vx, K.transpose(), w.tmp_u);
    detail::mul_sub(w.Vx, K.transpose(), w.Qu);
    detail::mul_add(w.Vx, w.Qxu, kff);
    detail::mul_set(w.SB, K.transpose(), w.Quu);  // reuse (nx x nu)
    detail::mul_add(w.Qxx, w.SB, K);
    detail::mul_sub(w.Qxx, K.transpose(), w.Qxu.transpose());
    detail::mul_sub(w.Qxx, w.Qxu, K);
    detail::symmetric_part(w.Vxx, w.Qxx);
  }
  end_costate();
  return true;
}

}  // namespace finger_lq
