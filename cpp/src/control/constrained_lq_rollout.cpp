// Theorem 2's predicted trajectory and the cost of a trajectory (control/constrained_lq_rollout.hpp).
#include "finger_lq/control/constrained_lq_rollout.hpp"

#include <string>

#include "finger_lq/errors.hpp"

namespace finger_lq {

ConstrainedLqRollout rollout_constrained_lq(const DaeRealisation& re, const RiccatiSequence& riccati,
                                            const ConstrainedLqSettings& settings, const ReducedCost& cost,
                                            const VecX& x0, const VecX& u0, const VecX& lambda0,
                                            const VecX& x_start) {
  detail::require_size(x_start.size(), x0.size(), "rollout", "x_start");
  detail::require(x_start.allFinite(), "rollout: x_start must be finite", "x_start");
  const int N = static_cast<int>(riccati.Kx.size());
  const Eigen::Index s = x0.size(), nr = re.V2.cols(), n = u0.size(), m = lambda0.size();
  ConstrainedLqRollout r;
  r.x.resize(N + 1, s);
  r.xbar.resize(N + 1, nr);
  r.lambda.resize(N, m);
  r.u.resize(N, n);
  VecX xbar = re.V2.transpose() * (x_start - x0);
  for (int k = 0; k < N; ++k) {
    const size_t i = static_cast<size_t>(k);
    const VecX du = -riccati.Kx[i] * xbar - riccati.feedforward[i];  // eq. 24
    r.xbar.row(k) = xbar.transpose();
    r.x.row(k) = (x0 + re.W2 * xbar).transpose();
    r.lambda.row(k) = (lambda0 + re.Dbar * xbar + re.Ebar * du).transpose();  // eq. 22
    r.u.row(k) = (u0 + du).transpose();
    xbar = (re.Abar * xbar + re.Bbar * du).eval();  // eq. 21
  }
  r.xbar.row(N) = xbar.transpose();
  r.x.row(N) = (x0 + re.W2 * xbar).transpose();
  r.cost = constrained_lq_trajectory_cost(settings, cost, u0, r.x, r.lambda, r.u);
  return r;
}

Scalar constrained_lq_trajectory_cost(const ConstrainedLqSettings& s, const ReducedCost& cost, const VecX& u0,
                                      const MatX& x, const MatX& lambda, const MatX& u) {
  const Eigen::Index N = u.rows(), dim = s.Q.rows(), m = s.P.rows(), n = s.R.rows();
  const auto shape = [](Eigen::Index rows, Eigen::Index cols) {
    return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
  };
  detail::require(u.cols() == n && N >= 1,
                  "trajectory_cost: u must be (N, " + std::to_string(n) + ") with N >= 1, got " + shape(u.rows(), u.cols()),
                  "u");
  detail::require(x.rows() == N + 1 && x.cols() == dim,
                  "trajectory_cost: x must be " + shape(N + 1, dim) + " (N + 1 states), got " + shape(x.rows(), x.cols()),
                  "x");
  detail::require(lambda.rows() == N && lambda.cols() == m,
                  "trajectory_cost: lambda must be " + shape(N, m) + ", got " + shape(lambda.rows(), lambda.cols()),
                  "lambda");
  detail::require(x.allFinite() && lambda.allFinite() && u.allFinite(),
                  "trajectory_cost: the trajectory must be finite", "x");
  const VecX x_ref = s.x_ref.size() ? s.x_ref : VecX::Zero(dim);
  const VecX l_ref = s.lambda_ref.size() ? s.lambda_ref : VecX::Zero(m);
  const VecX u_ref = s.u_ref_at_equilibrium ? u0 : (s.u_ref.size() ? s.u_ref : VecX::Zero(n));
  Scalar total = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const VecX dx = x.row(k).transpose() - x_ref;
    const VecX dl = lambda.row(k).transpose() - l_ref;
    const VecX du = u.row(k).transpose() - u_ref;
    total += 0.5 * (dx.dot(s.Q * dx) + dl.dot(s.P * dl) + du.dot(s.R * du));
  }
  const VecX dN = x.row(N).transpose() - cost.x_star;
  return total + 0.5 * dN.dot(s.Qf * dN);
}

}  // namespace finger_lq
