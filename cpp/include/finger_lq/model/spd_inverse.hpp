#pragma once
//! Closed-form inverse of a small symmetric positive definite matrix (n <= 3), and the selector
//! SmallSpdSolver<N> that the free dynamics use for the inertia matrix M(theta).
//!
//! Why: in an iLQR rollout each step waits on the previous one (theta -> M -> thetaddot -> the
//! next state), so the solve with M sits on a serial chain. An LDL^T of a 3 x 3 has three
//! dependent pivots, each a division; the adjugate formula needs one division, its cofactors are
//! independent of each other, and it gives M^-1 itself, which F_u = [0; M^-1] needs anyway
//! (BENCHMARKS.md, "What changed per iteration", second round).
//!
//! Accuracy: each cofactor and the determinant carry a relative error of a few eps |A|^2 / their
//! size, so the inverse has a forward error of about kappa(A) eps, as an inverse from a Cholesky
//! factor has; solving by X = A^-1 B is not backward stable, but its residual stays about kappa
//! eps |A| |X|. Meant for well-conditioned matrices such as a finger's inertia (kappa ~ 1e2); the
//! contact design keeps Eigen's LLT.
#include <cmath>
#include <limits>
#include <type_traits>

#include "finger_lq/fwd.hpp"
#include "finger_lq/model/spd_factor.hpp"

namespace finger_lq {

//! A^-1 of a symmetric positive definite N x N matrix, N = 1, 2 or 3, by the adjugate; reads
//! only A's lower triangle; the stored inverse is exactly symmetric. The same interface as
//! SpdFactor (compute, ok, solve, solve_in_place, inverse).
template <int N>
class SpdInverse {
  static_assert(N >= 1 && N <= 3, "SpdInverse: closed form for N = 1, 2, 3 (SpdFactor for larger sizes)");

 public:
  using MatN = Mat<N, N>;
  using VecN = Vec<N>;

  SpdInverse() = default;
  explicit SpdInverse(const MatN& A) { compute(A); }

  //! Returns false (and `ok()` is false) when A is not numerically positive definite: by
  //! Sylvester's criterion a leading principal minor <= 0 (they equal the products of the LDL^T
  //! pivots), or one not finite. The inverse is then NaN, so every solve returns NaN and a
  //! caller's non-finite check sees the failure.
  bool compute(const MatN& A) {
    bool pd = false;
    if constexpr (N == 1) {
      const Scalar a = A(0, 0);
      pd = a > 0 && std::isfinite(a);
      inv_(0, 0) = 1 / a;
    } else if constexpr (N == 2) {
      const Scalar a = A(0, 0), b = A(1, 0), d = A(1, 1);
      const Scalar det = a * d - b * b;
      pd = a > 0 && det > 0 && std::isfinite(det);
      const Scalar r = 1 / det;
      inv_(0, 0) = d * r;
      inv_(1, 1) = a * r;
      inv_(0, 1) = inv_(1, 0) = -b * r;
    } else {
      const Scalar a = A(0, 0), b = A(1, 0), c = A(2, 0), d = A(1, 1), e = A(2, 1), f = A(2, 2);
      // Cofactors of the symmetric matrix [a b c; b d e; c e f] (the adjugate is symmetric too).
      const Scalar c00 = d * f - e * e, c10 = c * e - b * f, c20 = b * e - c * d;
      const Scalar c11 = a * f - c * c, c21 = b * c - a * e, c22 = a * d - b * b;
      const Scalar det = a * c00 + b * c10 + c * c20;
      pd = a > 0 && c22 > 0 && det > 0 && std::isfinite(det);
      const Scalar r = 1 / det;
      inv_(0, 0) = c00 * r;
      inv_(1, 1) = c11 * r;
      inv_(2, 2) = c22 * r;
      inv_(1, 0) = inv_(0, 1) = c10 * r;
      inv_(2, 0) = inv_(0, 2) = c20 * r;
      inv_(2, 1) = inv_(1, 2) = c21 * r;
    }
    if (!pd || !inv_.allFinite()) {
      inv_.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
      return ok_ = false;
    }
    return ok_ = true;
  }

  bool ok() const { return ok_; }
  Eigen::Index size() const { return N; }
  //! A^-1 (exactly symmetric).
  const MatN& matrix_inverse() const { return inv_; }

  //! B <- A^-1 B for any number of columns.
  template <class Rhs>
  void solve_in_place(Eigen::MatrixBase<Rhs>& B) const {
    B = (inv_ * B).eval();
  }
  template <class Rhs>
  void solve_in_place(Eigen::MatrixBase<Rhs>&& B) const {
    solve_in_place(B);
  }

  //! A^-1 B as a new vector or matrix.
  template <class Rhs>
  typename Rhs::PlainObject solve(const Eigen::MatrixBase<Rhs>& B) const {
    typename Rhs::PlainObject X(B.rows(), B.cols());
    X.noalias() = inv_ * B;
    return X;
  }

  void inverse(MatN& Ainv) const { Ainv = inv_; }

 private:
  MatN inv_ = MatN::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  bool ok_ = false;
};

//! The run-time-sized counterpart of SmallSpdSolver, for Chain<Dynamic>'s M(theta): chosen by the run-time
//! size n, the closed-form SpdInverse<n> for n = 1, 2, 3 (computed by the very fixed-size code, on fixed-size
//! copies, so a Dynamic chain of the paper's n = 3 solves with M as Chain<3> does), SpdFactor's LDL^T above.
//! Storage bounded by MaxN (no heap allocation); A and the right-hand sides must have at most MaxN rows.
template <int MaxN>
class BoundedSpdSolver {
 public:
  using MatN = BoundedMat<Eigen::Dynamic, Eigen::Dynamic, MaxN, MaxN>;

  BoundedSpdSolver() = default;
  template <class MatA>
  explicit BoundedSpdSolver(const Eigen::MatrixBase<MatA>& A) {
    compute(A);
  }

  template <class MatA>
  bool compute(const Eigen::MatrixBase<MatA>& A) {
    n_ = A.rows();
    switch (n_) {
      case 1:
        return ok_ = inv1_.compute(A.template topLeftCorner<1, 1>());
      case 2:
        return ok_ = inv2_.compute(A.template topLeftCorner<2, 2>());
      case 3:
        return ok_ = inv3_.compute(A.template topLeftCorner<3, 3>());
      default:
        return ok_ = ldlt_.compute(A);
    }
  }

  bool ok() const { return ok_; }
  Eigen::Index size() const { return n_; }
  //! Whether A^-1 is at hand (n <= 3: the closed form), so that inverse() costs a copy only.
  bool inverse_at_hand() const { return n_ <= 3; }

  //! B <- A^-1 B for any number of columns.
  template <class Rhs>
  void solve_in_place(Eigen::MatrixBase<Rhs>& B) const {
    switch (n_) {
      case 1:
        solve_fixed<1>(inv1_, B);
        return;
      case 2:
        solve_fixed<2>(inv2_, B);
        return;
      case 3:
        solve_fixed<3>(inv3_, B);
        return;
      default:
        ldlt_.solve_in_place(B);
    }
  }
  template <class Rhs>
  void solve_in_place(Eigen::MatrixBase<Rhs>&& B) const {
    solve_in_place(B);
  }

  //! A^-1 B as a new vector or matrix (rows bounded by MaxN, as SpdFactor::solve).
  template <class Rhs>
  typename SpdFactor<Eigen::Dynamic, MaxN>::template SolveResult<Rhs> solve(const Eigen::MatrixBase<Rhs>& B) const {
    typename SpdFactor<Eigen::Dynamic, MaxN>::template SolveResult<Rhs> X = B;
    solve_in_place(X);
    return X;
  }

  //! Ainv = A^-1, exactly symmetric.
  template <class MatT>
  void inverse(MatT& Ainv) const {
    switch (n_) {
      case 1:
        Ainv = inv1_.matrix_inverse();
        return;
      case 2:
        Ainv = inv2_.matrix_inverse();
        return;
      case 3:
        Ainv = inv3_.matrix_inverse();
        return;
      default: {
        MatN W(n_, n_);
        ldlt_.inverse(W);
        Ainv = W;
      }
    }
  }

 private:
  // B <- inv B column by column through a fixed-size vector: the fixed-size SpdInverse<K>::solve's product.
  template <int K, class Rhs>
  static void solve_fixed(const SpdInverse<K>& inv, Eigen::MatrixBase<Rhs>& B) {
    for (Eigen::Index c = 0; c < B.cols(); ++c) {
      const Vec<K> b = B.col(c);
      B.col(c) = inv.solve(b);
    }
  }

  Eigen::Index n_ = 0;
  SpdInverse<1> inv1_;
  SpdInverse<2> inv2_;
  SpdInverse<3> inv3_;
  SpdFactor<Eigen::Dynamic, MaxN> ldlt_;
  bool ok_ = false;
};

//! The SPD solver the free dynamics use for M(theta): the closed-form SpdInverse for a fixed
//! N <= 3 (the paper's finger), SpdFactor's LDL^T for larger or run-time sizes.
template <int N>
using SmallSpdSolver = std::conditional_t<(N >= 1 && N <= 3), SpdInverse<(N >= 1 && N <= 3) ? N : 1>, SpdFactor<N>>;

}  // namespace finger_lq
