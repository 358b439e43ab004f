#pragma once
//! Square-root-free Cholesky factor A = L D L^T of the small symmetric positive definite matrices on the solvers'
//! hot paths (the chain's inertia M(theta), the iLQR's Q_uu), written as plain loops over the
//! compile-time size so that the compiler unrolls them for the paper's n = 3.
//!
//! Why not Eigen::LLT here: for a matrix right-hand side its solve goes through the blocked
//! triangular_solve_matrix with GEMM packing, and its factorisation through the blocked
//! llt_inplace; for 3 x 3 both cost several times the arithmetic (benchmarks/bench_model:
//! "factor + solve"). Backward stable for SPD matrices, as Cholesky is.
//! Allocation-free for a fixed N, and for N = Dynamic with a compile-time bound MaxN (stack storage,
//! as the Dynamic chain's M(theta)); with MaxN = Dynamic, the first compute() of a size allocates.
#include <cmath>
#include <limits>

#include "finger_lq/fwd.hpp"

namespace finger_lq {

template <int N, int MaxN = N>
class SpdFactor {
 public:
  using MatN = BoundedMat<N, N, MaxN, MaxN>;
  using VecN = BoundedVec<N, MaxN>;

  SpdFactor() = default;
  template <class MatA>
  explicit SpdFactor(const Eigen::MatrixBase<MatA>& A) {
    compute(A);
  }

  //! Factorises A = L D L^T (L unit lower triangular, D diagonal), reading only A's lower
  //! triangle. Square-root free: on the dynamics' critical path (theta -> M -> thetaddot -> the
  //! next state) each pivot then costs one division instead of a square root and a division.
  //! Returns false (and `ok()` is false) when A is not numerically positive definite: a pivot
  //! <= 0 or not finite. The factor is then filled with NaN, so every solve returns NaN and a
  //! caller's non-finite check sees the failure.
  template <class MatA>
  bool compute(const Eigen::MatrixBase<MatA>& A) {
    if constexpr (N == Eigen::Dynamic) {
      switch (A.rows()) {  // a run-time n <= 3: the same loops over a compile-time size (unrolled)
        case 1: return factor<1>(A);
        case 2: return factor<2>(A);
        case 3: return factor<3>(A);
        default: break;
      }
    }
    return factor<N>(A);
  }

  bool ok() const { return ok_; }
  Eigen::Index size() const { return L_.rows(); }
  //! The unit lower-triangular factor L (only its lower triangle is meaningful).
  const MatN& matrixL() const { return L_; }
  //! The pivots' reciprocals 1 / D_j.
  const VecN& inverse_pivots() const { return inv_d_; }

  //! B <- A^-1 B for any number of columns: L y = b, z = D^-1 y, L^T x = z.
  template <class Rhs>
  void solve_in_place(Eigen::MatrixBase<Rhs>& B) const {
    if constexpr (N == Eigen::Dynamic) {
      switch (L_.rows()) {  // as compute()
        case 1: return substitute<1>(B);
        case 2: return substitute<2>(B);
        case 3: return substitute<3>(B);
        default: break;
      }
    }
    substitute<N>(B);
  }
  template <class Rhs>
  void solve_in_place(Eigen::MatrixBase<Rhs>&& B) const {
    solve_in_place(B);
  }

 private:
  // compute() and solve_in_place() for the size K, known at compile time (K = Dynamic: the run-time size).
  // For N = Dynamic and n <= 3 the same operations in the same order as K = Dynamic, so the same numbers.
  template <int K, class MatA>
  bool factor(const Eigen::MatrixBase<MatA>& A) {
    const Eigen::Index n = K == Eigen::Dynamic ? A.rows() : K;
    L_.resize(n, n);
    inv_d_.resize(n);
    for (Eigen::Index j = 0; j < n; ++j) {
      // L_(j, k) for k < j holds L_jk D_k until row j is final (saves a product per term below).
      Scalar d = A(j, j);
      for (Eigen::Index k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k) * inv_d_[k];
      if (!(d > 0) || !std::isfinite(d)) {
        L_.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
        inv_d_.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
        return ok_ = false;
      }
      inv_d_[j] = 1 / d;
      L_(j, j) = 1;
      for (Eigen::Index k = 0; k < j; ++k) L_(j, k) *= inv_d_[k];  // row j is final: L_jk D_k -> L_jk
      for (Eigen::Index i = j + 1; i < n; ++i) {
        Scalar s = A(i, j);
        for (Eigen::Index k = 0; k < j; ++k) s -= L_(i, k) * L_(j, k);  // (L_ik D_k) L_jk
        L_(i, j) = s;                                                   // = L_ij D_j until row i is final
      }
    }
    return ok_ = true;
  }
  template <int K, class Rhs>
  void substitute(Eigen::MatrixBase<Rhs>& B) const {
    const Eigen::Index n = K == Eigen::Dynamic ? L_.rows() : K;
    for (Eigen::Index c = 0; c < B.cols(); ++c) {
      for (Eigen::Index i = 0; i < n; ++i) {
        Scalar s = B(i, c);
        for (Eigen::Index k = 0; k < i; ++k) s -= L_(i, k) * B(k, c);
        B(i, c) = s;
      }
      for (Eigen::Index i = n - 1; i >= 0; --i) {
        Scalar s = B(i, c) * inv_d_[i];
        for (Eigen::Index k = i + 1; k < n; ++k) s -= L_(k, i) * B(k, c);
        B(i, c) = s;
      }
    }
  }

 public:
  //! A^-1 B as a new vector or matrix: Rhs's plain type, its rows bounded by MaxN where Rhs's are not
  //! (so that a bounded factor's solve of a run-time-sized expression stays on the stack).
  template <class Rhs>
  using SolveResult = Eigen::Matrix<Scalar, Rhs::RowsAtCompileTime, Rhs::ColsAtCompileTime,
                                    int(Rhs::PlainObject::Options),
                                    Rhs::MaxRowsAtCompileTime == Eigen::Dynamic ? MaxN : Rhs::MaxRowsAtCompileTime,
                                    Rhs::MaxColsAtCompileTime>;
  template <class Rhs>
  SolveResult<Rhs> solve(const Eigen::MatrixBase<Rhs>& B) const {
    SolveResult<Rhs> X = B;
    solve_in_place(X);
    return X;
  }

  //! Ainv = A^-1 = L^-T D^-1 L^-1, exactly symmetric.
  void inverse(MatN& Ainv) const {
    const Eigen::Index n = L_.rows();
    MatN W(n, n);  // W = L^-1, unit lower triangular
    for (Eigen::Index j = 0; j < n; ++j) {
      W(j, j) = 1;
      for (Eigen::Index i = j + 1; i < n; ++i) {
        Scalar s = -L_(i, j);
        for (Eigen::Index k = j + 1; k < i; ++k) s -= L_(i, k) * W(k, j);
        W(i, j) = s;
      }
    }
    Ainv.resize(n, n);
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = j; i < n; ++i) {
        Scalar s = 0;
        for (Eigen::Index k = i; k < n; ++k) s += W(k, i) * inv_d_[k] * W(k, j);
        Ainv(i, j) = s;
        Ainv(j, i) = s;
      }
  }

 private:
  MatN L_;
  VecN inv_d_;
  bool ok_ = false;
};

}  // namespace finger_lq
