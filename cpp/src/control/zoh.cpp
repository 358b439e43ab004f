// The discretisations of zoh.hpp, compiled once: the matrix exponential (and its LU solve) stays out of
// the headers.
#include "finger_lq/control/zoh.hpp"

#include <cmath>
#include <string>

#include <unsupported/Eigen/MatrixFunctions>

#include "finger_lq/errors.hpp"

namespace finger_lq {

MatX matrix_exponential(const MatX& X) {
  detail::require(X.rows() == X.cols(), "matrix_exponential: X must be square, got " + std::to_string(X.rows()) +
                                            " x " + std::to_string(X.cols()));
  detail::require_finite(X, "matrix_exponential", "X");
  if (X.rows() == 0) return X;
  return X.exp();
}

DiscreteLinearModel discretise(const MatX& F, const MatX& G, Scalar dt, Discretisation how) {
  const char* w = "discretise";
  detail::require(F.rows() == F.cols(), std::string(w) + ": F must be square, got " + std::to_string(F.rows()) +
                                            " x " + std::to_string(F.cols()));
  detail::require_size(G.rows(), F.rows(), w, "G.rows");
  detail::require_finite(F, w, "F");
  detail::require_finite(G, w, "G");
  detail::require(std::isfinite(dt) && dt > 0, std::string(w) + ": dt must be finite and > 0, got " + detail::fmt(dt));
  const Eigen::Index s = F.rows(), nu = G.cols();
  DiscreteLinearModel out;
  if (how == Discretisation::ExplicitEuler) {
    out.A = MatX::Identity(s, s) + dt * F;
    out.B = dt * G;
    return out;
  }
  // Van Loan: exp([[F, G], [0, 0]] dt) = [[e^{F dt}, int_0^dt e^{F s} ds G], [0, I]].
  MatX aug = MatX::Zero(s + nu, s + nu);
  aug.topLeftCorner(s, s) = dt * F;
  aug.topRightCorner(s, nu) = dt * G;
  const MatX E = matrix_exponential(aug);
  out.A = E.topLeftCorner(s, s);
  out.B = E.topRightCorner(s, nu);
  return out;
}

}  // namespace finger_lq
