#pragma once
//! The backward pass's products with explicit Euler's Jacobians (eq. 8), block by block.
//!
//! x = (q, v) with n joints; x_{k+1} = x_k + dt F(x_k, u_k), F = (v, a(q, v, u)), so
//!   A = I + dt dF/dx = [ I         dt I        ]      B = dt dF/du = [ 0       ]
//!                      [ dt a_q    I + dt a_v  ],                    [ dt a_u  ].
//! The top block row of A is [I, dt I] and that of B is 0, exactly (EulerChainModel::step writes them
//! so), whatever the chain. Products with A and B then need only their bottom rows: A^T V A costs
//! two (2n x n) (n x 2n) products and two (n x n) (n x 2n) ones instead of two (2n)^3 ones, and
//! B^T V B one n^3 instead of (2n)^2 n. The same terms summed in another order: the results
//! differ from the dense products by round-off only (test_ilqr: the two passes side by side).
//!
//! A model opts in with `static constexpr bool kExplicitEulerBlocks = true` (EulerChainModel). Fixed sizes
//! (NX = 2 NU known at compile time) take it always; run-time sizes for n = 3 through fixed-size maps
//! (ilqr_backward.hpp, as small_product.hpp), other n the dense products.
#include <cassert>
#include <type_traits>

#include "finger_lq/fwd.hpp"

namespace finger_lq {
namespace detail {

template <class Model, class = void>
struct has_explicit_euler_blocks : std::false_type {};
template <class Model>
struct has_explicit_euler_blocks<Model, std::void_t<decltype(Model::kExplicitEulerBlocks)>>
    : std::bool_constant<Model::kExplicitEulerBlocks && Model::NX != Eigen::Dynamic &&
                         Model::NU != Eigen::Dynamic && Model::NX == 2 * Model::NU> {};

//! The run-time-sized twin: a Dynamic-sized model with explicit Euler's blocks (n = 3 dispatched at run time).
template <class Model, class = void>
struct has_run_time_euler_blocks : std::false_type {};
template <class Model>
struct has_run_time_euler_blocks<Model, std::void_t<decltype(Model::kExplicitEulerBlocks)>>
    : std::bool_constant<Model::kExplicitEulerBlocks && Model::NX == Eigen::Dynamic && Model::NU == Eigen::Dynamic> {};

//! Explicit Euler's A (NX x NX) and B (NX x NU) read through their bottom block rows.
template <int NX, int NU>
class EulerBlocks {
  static_assert(NX == 2 * NU, "explicit Euler of a chain: x = (q, v), u the joint torques");
  static constexpr int n = NU;

 public:
  //! Copies A's and B's bottom blocks (contiguous n x n matrices: the products below then run on whole
  //! columns); h = dt is A's top-right block's diagonal (exactly dt: EulerChainModel::step). The operands
  //! here and below are NX x NX, NX x NU, NX matrices and vectors, or fixed-size maps of run-time-sized ones.
  template <class MA, class MB>
  EulerBlocks(const MA& A, const MB& B)
      : a_q_(A.template bottomLeftCorner<n, n>()),
        a_v_(A.template bottomRightCorner<n, n>()),
        b_u_(B.template bottomRows<n>()),
        h_(A(0, n)) {
    assert((A.template topLeftCorner<n, n>().isIdentity(0)) && "A's top-left block is I");
    assert((B.template topRows<n>().isZero(0)) && "B's top rows are 0");
  }

  //! y = A^T x (y must not be x).
  template <class X, class Y>
  void At_times(const X& x, Y&& y) const {
    y.template head<n>() = x.template head<n>();
    y.template head<n>().noalias() += a_q_.transpose() * x.template tail<n>();
    y.template tail<n>() = h_ * x.template head<n>();
    y.template tail<n>().noalias() += a_v_.transpose() * x.template tail<n>();
  }

  //! y = B^T x.
  template <class X, class Y>
  void Bt_times(const X& x, Y&& y) const {
    y.noalias() = b_u_.transpose() * x.template tail<n>();
  }

  //! Y = X A for any X (NX x NX), column block by column block: [X_q + X_v a_q, h X_q + X_v a_v].
  template <class MX, class MY>
  void times_A(const MX& X, MY&& Y) const {
    const auto Xq = X.template leftCols<n>();
    const auto Xv = X.template rightCols<n>();
    Y.template leftCols<n>() = Xq;
    Y.template leftCols<n>().noalias() += Xv * a_q_;
    Y.template rightCols<n>() = h_ * Xq;
    Y.template rightCols<n>().noalias() += Xv * a_v_;
  }

  //! The Q-function's second derivatives from V = V_xx (symmetric, as the passes keep it):
  //! SA = V A, SB = V B, Qxx = A^T V A, Qxu = A^T V B, Quu = B^T V B. Qxx is formed as (V A)^T A, which
  //! equals A^T (V A) for a symmetric V, so that every product runs on whole columns; tmp is scratch.
  template <class MV, class MSA, class MSB, class MQxx, class MQxu, class MQuu, class MT>
  void congruences(const MV& V, MSA&& SA, MSB&& SB, MQxx&& Qxx, MQxu&& Qxu, MQuu&& Quu, MT&& tmp) const {
    times_A(V, SA);
    SB.noalias() = V.template rightCols<n>() * b_u_;
    tmp = SA.transpose();  // A^T V
    times_A(tmp, Qxx);
    Qxu.noalias() = tmp.template rightCols<n>() * b_u_;
    Quu.noalias() = b_u_.transpose() * SB.template bottomRows<n>();
  }

  //! The costate pass's products at a node: gu = B^T p, gs = A^T p.
  template <class P, class GU, class GS>
  void costate(const P& p, GU&& gu, GS&& gs) const {
    Bt_times(p, gu);
    At_times(p, gs);
  }

  //! The Gauss-Newton backward pass's products at a node: Q_x = A^T V_x, Q_u = B^T V_x and congruences().
  template <class VX, class VXX, class QX, class QU, class MSA, class MSB, class MQxx, class MQxu, class MQuu, class MT>
  void q_products(const VX& Vx, const VXX& Vxx, QX&& Qx, QU&& Qu, MSA&& SA, MSB&& SB, MQxx&& Qxx, MQxu&& Qxu,
                  MQuu&& Quu, MT&& tmp) const {
    At_times(Vx, Qx);
    Bt_times(Vx, Qu);
    congruences(Vxx, SA, SB, Qxx, Qxu, Quu, tmp);
  }

 private:
  Mat<NU, NU> a_q_;  // dt a_q
  Mat<NU, NU> a_v_;  // I + dt a_v
  Mat<NU, NU> b_u_;  // dt a_u
  Scalar h_;
};

}  // namespace detail
}  // namespace finger_lq
