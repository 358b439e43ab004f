#pragma once
//! Forward dynamics of the chain: free (eq. 6), with a given multiplier (eq. 17), and in
//! contact, where the DAE (eqs. 3-5) is solved for (thetaddot, lambda). Each returns the state
//! derivative xdot = (thetadot, thetaddot) and optionally its analytic Jacobians
//! (outputs named F_<out wrt>: F_x = dF/dx, F_u = dF/du, F_lambda = dF/dlambda).
#include <Eigen/Cholesky>
#include <string>
#include <type_traits>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/singular_values.hpp"
#include "finger_lq/model/spd_factor.hpp"
#include "finger_lq/model/spd_inverse.hpp"

namespace finger_lq {

//! J_Phi = dPhi/dp J(theta) (m x n): the constraint Jacobian in joint space.
//! The m x n constraint-space matrix type (bounded for Dynamic sizes: fwd.hpp).
template <int M, int N>
using ConstraintJointMat = BoundedMat<M, N, max_constraints(M), max_joints(N)>;
//! Its transpose's type, n x m.
template <int N, int M>
using JointConstraintMat = BoundedMat<N, M, max_joints(N), max_constraints(M)>;

template <int N, int M>
ConstraintJointMat<M, N> constraint_jacobian(const Chain<N>& chain, const Constraint<M>& constraint,
                                             const VecIn<N>& theta) {
  if constexpr (N == Dynamic) {
    // n = 3: the fixed-size Jacobian (Chain::fixed_size_twin). Else coefficient by coefficient: with a 16-column
    // bound Eigen classes the product as large and may take its packed GEMM path for a 1 x 2 times 2 x n product
    // (perf of HybridSimulator<Dynamic, Dynamic>'s tapping run: gemm_pack_lhs and this function, 3 %).
    if (const Chain<3>* c3 = chain.fixed_size_twin()) return constraint.jacobian() * c3->jacobian(Vec<3>(theta));
    return constraint.jacobian().lazyProduct(chain.jacobian(theta));
  } else {
    return constraint.jacobian() * chain.jacobian(theta);
  }
}

namespace detail {

//! The SPD solver of the free dynamics for M(theta): SmallSpdSolver<N> for a fixed N (the closed form
//! for n <= 3); for N = Dynamic its run-time counterpart BoundedSpdSolver (the same closed form for a
//! run-time n <= 3, else SpdFactor), in the bounded storage of Chain<Dynamic>'s matrices.
template <int N>
using InertiaSolver = std::conditional_t<N == Dynamic, BoundedSpdSolver<kMaxDynamicJoints>, SmallSpdSolver<N>>;
//! Eigen's LLT of M(theta) (the contact dynamics), bounded likewise.
template <int N>
using InertiaLlt = Eigen::LLT<typename Chain<N>::MatN>;

//! Fills F_x = [0 I; -M^-1 dtau/dtheta, -M^-1 dtau/dthetadot] and F_u = [0; M^-1] from the
//! inverse-dynamics derivatives at the solved acceleration (implicit function theorem), by
//! solves with M through `Factor`: SmallSpdSolver (the free dynamics, the solvers'
//! hot path: the closed-form M^-1 for n <= 3, else SpdFactor) or Eigen::LLT (the contact
//! dynamics: their design's dense-QP test sits at the edge of its conditioning, so they keep
//! Eigen's round-off; see test_constrained_lq).
template <int N, class Factor>
void forward_dynamics_jacobians(const Chain<N>& chain, const typename Chain<N>::LinkTrig& trig,
                                const typename Chain<N>::VecN& qd, const typename Chain<N>::VecN& qdd,
                                const Vec2& tip_force, const Factor& chol,
                                Mat<state_dim(N), state_dim(N)>* F_x, Mat<state_dim(N), N>* F_u) {
  const int n = chain.dof();
  // SpdFactor's LDL^T (n > 3, fixed or run-time) solves by substitution, column by column: F_x and F_u would
  // take 3n of them. One inverse and two products cost less (perf of the n = 12 chain's iLQR: the substitutions
  // were 29 % of it; BENCHMARKS.md, "Against Crocoddyl"). n <= 3 keeps the closed-form inverse's products.
  typename Chain<N>::MatN Minv;
  bool via_inverse = false;
  if constexpr (std::is_same_v<Factor, SpdFactor<N>> || std::is_same_v<Factor, BoundedSpdSolver<kMaxDynamicJoints>>) {
    via_inverse = F_x != nullptr;
    if constexpr (std::is_same_v<Factor, BoundedSpdSolver<kMaxDynamicJoints>>) via_inverse &= !chol.inverse_at_hand();
    if (via_inverse) {
      Minv.resize(n, n);
      chol.inverse(Minv);
    }
  }
  if (F_x) {
    typename Chain<N>::MatN d_q(n, n), d_qd(n, n);
    chain.inverse_dynamics_derivatives(trig, qd, qdd, tip_force, &d_q, &d_qd);
    F_x->resize(2 * n, 2 * n);
    F_x->topLeftCorner(n, n).setZero();
    F_x->topRightCorner(n, n).setIdentity();
    if (via_inverse) {
      // Coefficient-based products: no packed GEMM (its blocking would allocate for the bounded run-time sizes).
      F_x->bottomLeftCorner(n, n).noalias() = -Minv.lazyProduct(d_q);
      F_x->bottomRightCorner(n, n).noalias() = -Minv.lazyProduct(d_qd);
    } else {
      F_x->bottomLeftCorner(n, n) = -chol.solve(d_q);
      F_x->bottomRightCorner(n, n) = -chol.solve(d_qd);
    }
  }
  if (F_u) {
    F_u->resize(2 * n, n);
    F_u->topRows(n).setZero();
    if (via_inverse) {
      F_u->bottomRows(n) = Minv;
    } else if constexpr (std::is_same_v<Factor, SpdInverse<N>>) {
      F_u->bottomRows(n) = chol.matrix_inverse();  // already at hand
    } else if constexpr (std::is_same_v<Factor, BoundedSpdSolver<kMaxDynamicJoints>>) {
      Minv.resize(n, n);
      if (chol.inverse_at_hand())
        chol.inverse(Minv);
      else
        Minv = chol.solve(Chain<N>::MatN::Identity(n, n));
      F_u->bottomRows(n) = Minv;
    } else
      F_u->bottomRows(n) = chol.solve(Chain<N>::MatN::Identity(n, n));
  }
}

//! Y = M^-1 J_Phi^T (n x m) through the factor of M. For M = Dynamic (m <= 2) column by column: the factor then
//! solves vectors, where a matrix right-hand side of run-time width went through Eigen's blocked
//! triangular_solve_matrix (perf: 7 % of HybridSimulator<Dynamic, Dynamic>'s contact phase). For a fixed M the
//! one solve as before.
template <int N, int M, class Factor>
JointConstraintMat<N, M> solve_constraint_transpose(const Factor& chol, const ConstraintJointMat<M, N>& JPhi) {
  if constexpr (M == Dynamic) {
    JointConstraintMat<N, M> Y(JPhi.cols(), JPhi.rows());
    for (Eigen::Index c = 0; c < JPhi.rows(); ++c) Y.col(c) = chol.solve(JPhi.row(c).transpose());
    return Y;
  } else {
    return chol.solve(JPhi.transpose());
  }
}

//! Eigen's LDLT of a run-time-sized Schur complement S (m x m, m = 1 or 2: the constraints of a planar
//! fingertip), by the run-time m on the fixed-size LDLT<Mat<m, m>> (the very factor of a fixed M, with the
//! same round-off), as BoundedSpdSolver does for M^-1. The part of Eigen::LDLT's interface used here.
class ConstraintLdlt {
 public:
  template <class MatS>
  explicit ConstraintLdlt(const Eigen::MatrixBase<MatS>& S) : m_(S.rows()) {
    if (m_ == 1)
      l1_.compute(S.template topLeftCorner<1, 1>());
    else
      l2_.compute(S.template topLeftCorner<2, 2>());
  }
  //! The pivots D (m).
  ConstraintVec<Dynamic> vectorD() const {
    if (m_ == 1) return l1_.vectorD();
    return l2_.vectorD();
  }
  //! S^-1 b (m).
  template <class Rhs>
  ConstraintVec<Dynamic> solve(const Eigen::MatrixBase<Rhs>& b) const {
    const ConstraintVec<Dynamic> r = b;
    if (m_ == 1) return l1_.solve(r.template head<1>());
    return l2_.solve(r.template head<2>());
  }

 private:
  Eigen::Index m_;
  Eigen::LDLT<Mat<1, 1>> l1_;
  Eigen::LDLT<Mat<2, 2>> l2_;
};
//! The factor of the m x m Schur complement J_Phi M^-1 J_Phi^T: Eigen's LDLT for a fixed M, ConstraintLdlt for
//! M = Dynamic.
template <int M>
using SchurLdlt = std::conditional_t<M == Dynamic, ConstraintLdlt,
                                     Eigen::LDLT<BoundedMat<M, M, max_constraints(M), max_constraints(M)>>>;

template <int N>
void check_state(const Chain<N>& chain, Eigen::Index x_size, Eigen::Index u_size, const char* where) {
  if (N == Dynamic) {
    require_size(x_size, 2 * chain.dof(), where, "x");
    require_size(u_size, chain.dof(), where, "u");
  }
}

}  // namespace detail

//! Free forward dynamics xdot = F(x, u) (eq. 6): thetaddot = M^-1 (u - C - G).
//! x = (theta, thetadot) [rad, rad/s] (2n), u = tau [N m] (n).
//! For N = Dynamic the result and every temporary are bounded (fwd.hpp): no heap allocation when the
//! Jacobians' matrices already have their sizes.
template <int N>
StateVec<N> free_dynamics(const Chain<N>& chain, const VecIn<state_dim(N)>& x, const VecIn<N>& u,
                          Mat<state_dim(N), state_dim(N)>* F_x = nullptr, Mat<state_dim(N), N>* F_u = nullptr) {
  using VecN = typename Chain<N>::VecN;
  detail::check_state(chain, x.size(), u.size(), "free_dynamics");
  if constexpr (N == Dynamic)
    if (const Chain<3>* c3 = chain.fixed_size_twin()) {  // n = 3: the fixed-size code (Chain::fixed_size_twin)
      Mat<6, 6> A;
      Mat<6, 3> B;
      const StateVec<N> xdot = free_dynamics<3>(*c3, Vec<6>(x), Vec<3>(u), F_x ? &A : nullptr, F_u ? &B : nullptr);
      if (F_x) *F_x = A;
      if (F_u) *F_u = B;
      return xdot;
    }
  const int n = chain.dof();
  const VecN q = x.head(n), qd = x.tail(n);
  const auto trig = chain.fast_link_trig(q);                      // once for M, C, G and the Jacobians
  const detail::InertiaSolver<N> chol(chain.mass_matrix(trig));  // M > 0 for valid parameters; NaN in, NaN out
  const VecN qdd = chol.solve(u - chain.nonlinear_effects(trig, qd));
  detail::forward_dynamics_jacobians(chain, trig, qd, qdd, Vec2::Zero().eval(), chol, F_x, F_u);
  StateVec<N> xdot(2 * n);
  xdot << qd, qdd;
  return xdot;
}

//! Second derivatives of the free forward dynamics contracted with a covector c (n), analytic:
//! H_xx = d2(c^T thetaddot)/dx2 (2n x 2n, symmetric) and H_ux = d2(c^T thetaddot)/du dx (n x 2n);
//! d2/du2 = 0 because thetaddot is affine in u. Full DDP needs these with c = dt V'_v (eq. 8).
//!
//! Method: differentiate tau(theta, thetadot, thetaddot(x, u)) = u twice and contract with
//! mu = M^-1 c. With Z = M^-1 d(M mu)/dtheta and the inverse-dynamics partials D_x = [D_q D_v]:
//!   H_xx = -d2(mu^T tau)/dx2 + [Z^T D_x; 0] + [Z^T D_x; 0]^T,   H_ux = [-Z, 0],
//! since d thetaddot/dx = -M^-1 D_x, d thetaddot/du = M^-1 and tau is linear in thetaddot.
template <int N>
void free_dynamics_second_order(const Chain<N>& chain, const VecIn<state_dim(N)>& x, const VecIn<N>& u,
                                const VecIn<N>& c, Mat<state_dim(N), state_dim(N)>& H_xx,
                                Mat<N, state_dim(N)>& H_ux) {
  using VecN = typename Chain<N>::VecN;
  using MatN = typename Chain<N>::MatN;
  detail::check_state(chain, x.size(), u.size(), "free_dynamics_second_order");
  if (N == Dynamic) detail::require_size(c.size(), chain.dof(), "free_dynamics_second_order", "c");
  if constexpr (N == Dynamic)
    if (const Chain<3>* c3 = chain.fixed_size_twin()) {  // n = 3: the fixed-size code (Chain::fixed_size_twin)
      Mat<6, 6> Hxx;
      Mat<3, 6> Hux;
      free_dynamics_second_order<3>(*c3, Vec<6>(x), Vec<3>(u), Vec<3>(c), Hxx, Hux);
      H_xx = Hxx;
      H_ux = Hux;
      return;
    }
  const int n = chain.dof();
  const VecN q = x.head(n), qd = x.tail(n);
  const auto trig = chain.fast_link_trig(q);  // as free_dynamics: the derivatives of the same function
  const detail::InertiaSolver<N> chol(chain.mass_matrix(trig));  // M > 0 for valid parameters; NaN in, NaN out
  const VecN qdd = chol.solve(u - chain.nonlinear_effects(trig, qd));
  const VecN mu = chol.solve(c);
  const Vec2 no_force = Vec2::Zero();
  MatN W_qq(n, n), W_qv(n, n), W_vv(n, n), D_q(n, n), D_v(n, n), Y(n, n);
  chain.inverse_dynamics_hessian(trig, qd, qdd, no_force, mu, W_qq, W_qv, W_vv);
  chain.inverse_dynamics_derivatives(trig, qd, qdd, no_force, &D_q, &D_v);
  chain.mass_matrix_product_derivative(trig, mu, Y);
  const MatN Z = chol.solve(Y);
  MatN ZD(n, n);
  ZD.noalias() = Z.transpose() * D_q;
  H_xx.resize(2 * n, 2 * n);
  // W_qq and W_vv are symmetric up to the round-off of their cumulative sums: mirror them, so that
  // H_xx is exactly symmetric (DDP adds it to Q_xx).
  H_xx.topLeftCorner(n, n) = ZD + ZD.transpose() - Scalar(0.5) * (W_qq + W_qq.transpose());
  ZD.noalias() = Z.transpose() * D_v;
  H_xx.topRightCorner(n, n) = ZD - W_qv;
  H_xx.bottomLeftCorner(n, n) = H_xx.topRightCorner(n, n).transpose();
  H_xx.bottomRightCorner(n, n) = Scalar(-0.5) * (W_vv + W_vv.transpose());
  H_ux.resize(n, 2 * n);
  H_ux.leftCols(n) = -Z;
  H_ux.rightCols(n).setZero();
}

//! Forward dynamics with a given multiplier, xdot = F(x, u, lambda) (eq. 17):
//! thetaddot = M^-1 (u - C - G - J_Phi^T lambda). lambda > 0 presses on the surface.
template <int N, int M>
StateVec<N> constrained_dynamics(const Chain<N>& chain, const Constraint<M>& constraint,
                                 const VecIn<state_dim(N)>& x, const VecIn<N>& u, const VecIn<M>& lambda,
                                 Mat<state_dim(N), state_dim(N)>* F_x = nullptr, Mat<state_dim(N), N>* F_u = nullptr,
                                 Mat<state_dim(N), M>* F_lambda = nullptr) {
  using VecN = typename Chain<N>::VecN;
  detail::check_state(chain, x.size(), u.size(), "constrained_dynamics");
  if (M == Dynamic) detail::require_size(lambda.size(), constraint.count(), "constrained_dynamics", "lambda");
  const int n = chain.dof();
  const VecN q = x.head(n), qd = x.tail(n);
  const Vec2 f = constraint.jacobian().transpose() * lambda;  // eq. 5
  const auto trig = chain.link_trig(q);
  const detail::InertiaLlt<N> chol(chain.mass_matrix(trig));  // Eigen's round-off kept for the contact design (see above)
  const VecN qdd = chol.solve(u - chain.nonlinear_effects(trig, qd) - chain.tip_force_torque(trig, f));
  detail::forward_dynamics_jacobians(chain, trig, qd, qdd, f, chol, F_x, F_u);
  if (F_lambda) {
    F_lambda->setZero(2 * n, constraint.count());
    const ConstraintJointMat<M, N> JPhi = constraint.jacobian() * chain.jacobian(trig);  // constraint_jacobian
    F_lambda->bottomRows(n) = -chol.solve(JPhi.transpose());
  }
  StateVec<N> xdot(2 * n);
  xdot << qd, qdd;
  return xdot;
}

//! The solution of the contact DAE at one instant.
template <int N, int M>
struct ContactSolution {
  StateVec<N> xdot;         //!< (thetadot, thetaddot) [rad/s, rad/s^2] (2n); bounded for N = Dynamic
  ConstraintVec<M> lambda;  //!< multipliers [N] (m); lambda > 0 presses; bounded for M = Dynamic
};

//! Solves the constrained dynamics (eqs. 3-5) for (thetaddot, lambda):
//!   [M  J_Phi^T] [thetaddot]   [u - C - G                          ]
//!   [J_Phi   0 ] [lambda   ] = [phi_ddot_target - Jdot_Phi thetadot]
//! by the Schur complement J_Phi M^-1 J_Phi^T. `phi_ddot_target` (m) is the constraint
//! acceleration asked for: zero for the ideal DAE, a Baumgarte term in a simulator.
//! Throws NumericalError naming the rank if rank(J_Phi) < m at theta.
template <int N, int M>
ContactSolution<N, M> contact_dynamics(const Chain<N>& chain, const Constraint<M>& constraint,
                                       const VecIn<state_dim(N)>& x, const VecIn<N>& u,
                                       const VecIn<M>& phi_ddot_target) {
  using VecN = typename Chain<N>::VecN;
  using MatMM = BoundedMat<M, M, max_constraints(M), max_constraints(M)>;
  detail::check_state(chain, x.size(), u.size(), "contact_dynamics");
  const int n = chain.dof(), m = constraint.count();
  if (M == Dynamic) detail::require_size(phi_ddot_target.size(), m, "contact_dynamics", "phi_ddot_target");
  if constexpr (N == Dynamic)
    if (const Chain<3>* c3 = chain.fixed_size_twin()) {  // n = 3: the fixed-size chain (Chain::fixed_size_twin)
      if constexpr (M == Dynamic) {  // and m fixed too (Constraint::fixed_size_twin1/2): the fixed-size code
        ContactSolution<N, M> out;
        if (const Constraint<1>* k1 = constraint.fixed_size_twin1()) {
          const ContactSolution<3, 1> sol = contact_dynamics<3, 1>(*c3, *k1, Vec<6>(x), Vec<3>(u),
                                                                   Vec<1>(phi_ddot_target));
          out.xdot = sol.xdot;
          out.lambda = sol.lambda;
          return out;
        }
        if (const Constraint<2>* k2 = constraint.fixed_size_twin2()) {
          const ContactSolution<3, 2> sol =
              contact_dynamics<3, 2>(*c3, *k2, Vec<6>(x), Vec<3>(u), Vec<2>(phi_ddot_target));
          out.xdot = sol.xdot;
          out.lambda = sol.lambda;
          return out;
        }
      }
      const ContactSolution<3, M> sol = contact_dynamics<3, M>(*c3, constraint, Vec<6>(x), Vec<3>(u), phi_ddot_target);
      ContactSolution<N, M> out;
      out.xdot = sol.xdot;
      out.lambda = sol.lambda;
      return out;
    }
  const VecN q = x.head(n), qd = x.tail(n);
  const auto trig = chain.link_trig(q);  // once for the kinematics, M, C and G
  const typename Chain<N>::Mat2N J = chain.jacobian(trig);
  const ConstraintJointMat<M, N> JPhi = constraint.jacobian() * J;  // constraint_jacobian
  const Vec2 p = chain.fingertip(trig);
  const Vec2 pdot = J * qd;
  const ConstraintVec<M> gamma =
      constraint.jacobian() * chain.jacobian_dot_times_velocity(trig, qd) + constraint.curvature(p, pdot);
  const detail::InertiaLlt<N> chol(chain.mass_matrix(trig));  // as constrained_dynamics
  const VecN qdd_free = chol.solve(u - chain.nonlinear_effects(trig, qd));
  const JointConstraintMat<N, M> Y = detail::solve_constraint_transpose<N, M>(chol, JPhi);  // M^-1 J_Phi^T (n x m)
  const MatMM S = JPhi * Y;  // Schur complement (m x m), SPD iff rank m
  const detail::SchurLdlt<M> ldlt(S);
  const Scalar dmax = ldlt.vectorD().cwiseAbs().maxCoeff();
  const Scalar dmin = ldlt.vectorD().minCoeff();
  if (!(dmin > 1e-14 * dmax) || !(dmax > 0)) {
    const VecX sv = detail::singular_values(JPhi);  // the error path only: allocates
    Eigen::Index rank = 0;
    for (Eigen::Index i = 0; i < sv.size(); ++i)
      if (sv[i] > 1e-7 * sv[0] && sv[0] > 0) ++rank;
    throw NumericalError("contact_dynamics: the constraint Jacobian dPhi/dp J must have rank m = " + std::to_string(m) +
                             ", got rank " + std::to_string(rank) + " at this posture",
                         "J_Phi", static_cast<int>(rank), m);
  }
  ContactSolution<N, M> out;
  out.lambda = ldlt.solve(JPhi * qdd_free + gamma - phi_ddot_target);
  out.xdot.resize(2 * n);
  out.xdot << qd, qdd_free - Y * out.lambda;
  return out;
}

//! contact_dynamics with phi_ddot_target = 0: the ideal DAE.
template <int N, int M>
ContactSolution<N, M> contact_dynamics(const Chain<N>& chain, const Constraint<M>& constraint,
                                       const VecIn<state_dim(N)>& x, const VecIn<N>& u) {
  return contact_dynamics(chain, constraint, x, u, ConstraintVec<M>::Zero(constraint.count()).eval());
}

// Explicit instantiations for n = 3 and Dynamic (the contact functions for m = 1, and for m = Dynamic
// with n = Dynamic, the Python bindings' sizes): declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_DYNAMICS_INSTANTIATIONS(EXTERN, N)                                                              \
  EXTERN template StateVec<N> free_dynamics<N>(const Chain<N>&, const VecIn<state_dim(N)>&, const VecIn<N>&,       \
                                               Mat<state_dim(N), state_dim(N)>*, Mat<state_dim(N), N>*);           \
  EXTERN template void free_dynamics_second_order<N>(const Chain<N>&, const VecIn<state_dim(N)>&, const VecIn<N>&, \
                                                     const VecIn<N>&, Mat<state_dim(N), state_dim(N)>&,           \
                                                     Mat<N, state_dim(N)>&);
#define FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(EXTERN, N, M)                                                       \
  EXTERN template StateVec<N> constrained_dynamics<N, M>(const Chain<N>&, const Constraint<M>&,                      \
                                                         const VecIn<state_dim(N)>&, const VecIn<N>&, const VecIn<M>&, \
                                                         Mat<state_dim(N), state_dim(N)>*, Mat<state_dim(N), N>*,      \
                                                         Mat<state_dim(N), M>*);                                       \
  EXTERN template ContactSolution<N, M> contact_dynamics<N, M>(const Chain<N>&, const Constraint<M>&,                 \
                                                               const VecIn<state_dim(N)>&, const VecIn<N>&,           \
                                                               const VecIn<M>&);                                      \
  EXTERN template ContactSolution<N, M> contact_dynamics<N, M>(const Chain<N>&, const Constraint<M>&,                 \
                                                               const VecIn<state_dim(N)>&, const VecIn<N>&);
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_DYNAMICS_INSTANTIATIONS(extern, 3)
FINGER_LQ_DYNAMICS_INSTANTIATIONS(extern, Dynamic)
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(extern, 3, 1)
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(extern, 3, 2)
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(extern, Dynamic, 1)
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(extern, Dynamic, 2)
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(extern, Dynamic, Dynamic)
#endif

}  // namespace finger_lq
