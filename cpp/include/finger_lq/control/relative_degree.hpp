#pragma once
//! Control and constraint relative degrees of the linearised DAE (19)-(20) (Definitions 1-2):
//!   r_i     = 1 + min { j : D_i A^j B != 0 },   sigma_i = 1 + min { j : D_i A^j C != 0 }.
//!
//! "Is zero" is decided relative to the sizes of the factors, never absolutely: D carries a factor dt, so
//! for the paper's finger ||D A B|| ~ 4e-7 and ||D A C|| ~ 2e-8 (problem.md) although neither is zero. A
//! product counts as zero when ||D_i A^j X|| <= zero_tolerance * ||D_i A^j|| * ||X|| (Frobenius norms), i.e.
//! when it is at the level of the round-off of forming it. Only j < 2n is tried: by Cayley-Hamilton a
//! product that vanishes for j < 2n vanishes for every j (infinite relative degree).
#include <limits>
#include <string>
#include <vector>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! Marks an infinite relative degree (the input never reaches the constraint output).
constexpr int kInfiniteRelativeDegree = std::numeric_limits<int>::max();

//! r_i and sigma_i of every constraint output i = 1..m.
struct RelativeDegrees {
  std::vector<int> r;      //!< control relative degrees r_i (Definition 1), kInfiniteRelativeDegree if none
  std::vector<int> sigma;  //!< constraint relative degrees sigma_i (Definition 2), finite
  //! sigma_1 + ... + sigma_m: the number of state directions the constraints remove.
  int sigma_sum() const {
    int s = 0;
    for (int v : sigma) s += v;
    return s;
  }
};

namespace detail {
//! 1 + the first j < 2n with D_i A^j X "non-zero" (relative test), or kInfiniteRelativeDegree.
inline int relative_degree_row(const MatX& A, const MatX& X, const MatX& Di, Scalar zero_tolerance) {
  const Eigen::Index s = A.rows();
  const Scalar xnorm = X.norm();
  MatX row = Di;  // D_i A^j (1 x 2n)
  for (Eigen::Index j = 0; j < s; ++j) {
    const Scalar value = (row * X).norm();
    if (value > zero_tolerance * row.norm() * xnorm) return static_cast<int>(j + 1);
    row = (row * A).eval();
  }
  return kInfiniteRelativeDegree;
}
}  // namespace detail

//! Relative degrees of (A (2n x 2n), B (2n x n), C (2n x m), D (m x 2n)) (Definitions 1-2).
//! Throws InvalidArgument for wrong sizes, a zero tolerance outside (0, 1), an infinite constraint
//! relative degree (C never reaches constraint i), or sigma_i > r_i (the realisation (21)-(22) needs
//! sigma_i <= r_i, section III.B).
inline RelativeDegrees relative_degrees(const MatX& A, const MatX& B, const MatX& C, const MatX& D,
                                        Scalar zero_tolerance = 1e-10) {
  const char* w = "relative_degrees";
  const Eigen::Index s = A.rows(), m = D.rows();
  detail::require(s >= 1, std::string(w) + ": A must be square and non-empty, got 0 rows");
  detail::require_size(A.cols(), s, w, "A.cols");
  detail::require_size(B.rows(), s, w, "B.rows");
  detail::require_size(C.rows(), s, w, "C.rows");
  detail::require_size(C.cols(), m, w, "C.cols (one column per constraint, D.rows)");
  detail::require_size(D.cols(), s, w, "D.cols");
  detail::require(m >= 1, std::string(w) + ": D must have at least one row (constraint), got 0");
  detail::require(B.cols() >= 1, std::string(w) + ": B must have at least one column, got 0");
  detail::require(std::isfinite(zero_tolerance) && zero_tolerance > 0 && zero_tolerance < 1,
                  std::string(w) + ": zero_tolerance must lie in (0, 1), got " + detail::fmt(zero_tolerance));
  detail::require_finite(A, w, "A");
  detail::require_finite(B, w, "B");
  detail::require_finite(C, w, "C");
  detail::require_finite(D, w, "D");
  RelativeDegrees out;
  for (Eigen::Index i = 0; i < m; ++i) {
    const MatX Di = D.row(i);
    const int r = detail::relative_degree_row(A, B, Di, zero_tolerance);
    const int sigma = detail::relative_degree_row(A, C, Di, zero_tolerance);
    if (sigma == kInfiniteRelativeDegree)
      throw InvalidArgument(std::string(w) + ": constraint " + std::to_string(i) +
                            " has no finite constraint relative degree (D_i A^j C = 0 for all j < " +
                            std::to_string(s) + "): the multiplier cannot be determined");
    if (sigma > r)
      throw InvalidArgument(std::string(w) + ": constraint " + std::to_string(i) + " must have sigma_i <= r_i, got sigma_" +
                            std::to_string(i) + " = " + std::to_string(sigma) + " > r_" + std::to_string(i) + " = " +
                            std::to_string(r));
    out.r.push_back(r);
    out.sigma.push_back(sigma);
  }
  return out;
}

}  // namespace finger_lq
