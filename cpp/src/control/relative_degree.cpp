// Relative degrees (Definitions 1-2), compiled once.
#include "finger_lq/control/relative_degree.hpp"

#include <cmath>
#include <string>

namespace finger_lq {

namespace detail {
int relative_degree_row(const MatX& A, const MatX& X, const MatX& Di, Scalar zero_tolerance) {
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

RelativeDegrees relative_degrees(const MatX& A, const MatX& B, const MatX& C, const MatX& D, Scalar zero_tolerance) {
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
      throw InvalidArgument(std::string(w) + ": constraint " + std::to_string(i) +
                            " must have sigma_i <= r_i, got sigma_" + std::to_string(i) + " = " +
                            std::to_string(sigma) + " > r_" + std::to_string(i) + " = " + std::to_string(r));
    out.r.push_back(r);
    out.sigma.push_back(sigma);
  }
  return out;
}

}  // namespace finger_lq
