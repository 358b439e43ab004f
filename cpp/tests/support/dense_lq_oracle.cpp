// The dense oracle's numerics, compiled once for the contact design's tests (test_constrained_lq.cpp) and the
// lagged design's (test_actuator.cpp): only the thin adapters from a design type to these views are templates
// (dense_lq_oracle.hpp), so the dense least squares, the eigenvalue checks and the comparisons are not compiled
// again for every design type a test names.
#include "support/dense_lq_oracle.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

namespace finger_lq::test {

// Square root L with X = L^T L of a symmetric PSD matrix (eigen-decomposition, negatives clamped).
MatX psd_sqrt(const MatX& X) {
  const Eigen::SelfAdjointEigenSolver<MatX> es(X);
  return es.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

double full_cost(const DenseProblem& p, const std::vector<VecX>& x, const std::vector<VecX>& l,
                        const std::vector<VecX>& u) {
  double J = 0;
  for (int k = 0; k < p.N; ++k) {
    const VecX ex = x[k] - p.x_ref, el = l[k] - p.lambda_ref, eu = u[k] - p.u_ref;
    J += 0.5 * (ex.dot(p.Q * ex) + el.dot(p.P * el) + eu.dot(p.R * eu));
    if (k == p.N - 1 && p.P_last.size()) J += 0.5 * el.dot(p.P_last * el);
  }
  const VecX ef = x[p.N] - p.x_star;
  return J + 0.5 * ef.dot(p.Qf * ef);
}

// Rolls the full linear DAE forward under the controls u: lambda_k from D A delta x_{k+1} = 0.
void rollout(const DenseProblem& p, const VecX& x_init, const std::vector<VecX>& u, std::vector<VecX>& x,
                    std::vector<VecX>& l) {
  const MatX DA = p.D * p.A;
  const Eigen::FullPivLU<MatX> G(DA * p.C);
  x.assign(p.N + 1, VecX());
  l.assign(p.N, VecX());
  x[0] = x_init;
  for (int k = 0; k < p.N; ++k) {
    const VecX dx = x[k] - p.x0, du = u[k] - p.u0;
    const VecX free_next = p.A * dx + p.B * du;
    const VecX dl = -G.solve(DA * free_next);
    l[k] = p.lambda0 + dl;
    x[k + 1] = p.x0 + free_next + p.C * dl;
  }
}

DenseSolution solve_dense(const DenseProblem& p, const VecX& x_init) {
  const Eigen::Index s = p.A.rows(), n = p.B.cols(), m = p.D.rows();
  const MatX DA = p.D * p.A;
  const Eigen::FullPivLU<MatX> G(DA * p.C);
  const MatX Lx = -G.solve(DA * p.A), Lu = -G.solve(DA * p.B);  // delta lambda = Lx dx + Lu du
  const MatX Ac = p.A + p.C * Lx, Bc = p.B + p.C * Lu;
  const MatX sQ = psd_sqrt(p.Q), sQf = psd_sqrt(p.Qf), sP = psd_sqrt(p.P), sR = psd_sqrt(p.R);
  const bool last_force = p.P_last.size() > 0;
  const MatX sPl = last_force ? psd_sqrt(p.P_last) : MatX();
  const Eigen::Index nu = p.N * n, rows = p.N * (s + m + n) + s + (last_force ? m : 0);
  MatX Mx = MatX::Zero(s, nu);  // d(delta x_k)/dU
  VecX ax = x_init - p.x0;      // delta x_k at U = 0
  MatX M = MatX::Zero(rows, nu);
  VecX r0 = VecX::Zero(rows);
  Eigen::Index row = 0;
  for (int k = 0; k < p.N; ++k) {
    MatX Mu = MatX::Zero(n, nu);
    Mu.block(0, k * n, n, n).setIdentity();
    M.middleRows(row, s) = sQ * Mx;
    r0.segment(row, s) = sQ * (p.x0 + ax - p.x_ref);
    row += s;
    M.middleRows(row, m) = sP * (Lx * Mx + Lu * Mu);
    r0.segment(row, m) = sP * (p.lambda0 + Lx * ax - p.lambda_ref);
    row += m;
    M.middleRows(row, n) = sR * Mu;
    r0.segment(row, n) = sR * (p.u0 - p.u_ref);
    row += n;
    if (last_force && k == p.N - 1) {  // the multiplier of the last step once more, with weight P_last
      M.middleRows(row, m) = sPl * (Lx * Mx + Lu * Mu);
      r0.segment(row, m) = sPl * (p.lambda0 + Lx * ax - p.lambda_ref);
      row += m;
    }
    Mx = (Ac * Mx + Bc * Mu).eval();
    ax = (Ac * ax).eval();
  }
  M.middleRows(row, s) = sQf * Mx;
  r0.segment(row, s) = sQf * (p.x0 + ax - p.x_star);
  const VecX dU = M.colPivHouseholderQr().solve(-r0);
  DenseSolution out;
  out.u.resize(p.N);
  for (int k = 0; k < p.N; ++k) out.u[k] = p.u0 + dU.segment(k * n, n);
  rollout(p, x_init, out.u, out.x, out.lambda);
  out.cost = full_cost(p, out.x, out.lambda, out.u);
  return out;
}

// A state on the linear constraint manifold {D dx = 0, D A dx = 0}, found without the realisation:
// the component of a random vector orthogonal to the rows of [D; D A] (least squares by QR).
VecX state_on_manifold(const DenseProblem& p, double scale) {
  const Eigen::Index s = p.A.rows();
  MatX E(2 * p.D.rows(), s);
  E << p.D, p.D * p.A;
  const VecX y = scale * random_vector(s, -1, 1);
  const MatX Et = E.transpose();
  const VecX coef = Et.colPivHouseholderQr().solve(y);
  return p.x0 + (y - Et * coef);
}

double max_abs(const std::vector<VecX>& v) {
  double m = 0;
  for (const auto& e : v) m = std::max(m, e.cwiseAbs().maxCoeff());
  return m;
}
double max_diff(const std::vector<VecX>& a, const std::vector<VecX>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, (a[i] - b[i]).cwiseAbs().maxCoeff());
  return m;
}

// Theorem 2's law rolled out on the full linear DAE from x_init.
DenseSolution theorem2_rollout(const ControlLaw& control, const DenseProblem& p, const VecX& x_init) {
  DenseSolution out;
  out.u.resize(p.N);
  out.x.assign(p.N + 1, VecX());
  out.lambda.assign(p.N, VecX());
  out.x[0] = x_init;
  // Roll out step by step: u_k depends on x_k.
  const MatX DA = p.D * p.A;
  const Eigen::FullPivLU<MatX> G(DA * p.C);
  for (int k = 0; k < p.N; ++k) {
    out.u[k] = control(out.x[k], k);
    const VecX dx = out.x[k] - p.x0, du = out.u[k] - p.u0;
    const VecX free_next = p.A * dx + p.B * du;
    const VecX dl = -G.solve(DA * free_next);
    out.lambda[k] = p.lambda0 + dl;
    out.x[k + 1] = p.x0 + free_next + p.C * dl;
  }
  out.cost = full_cost(p, out.x, out.lambda, out.u);
  return out;
}

void check_identities(const LinearisationView& lin, const RealisationView& re) {
  const double eps = std::numeric_limits<double>::epsilon();
  const Eigen::Index s = lin.A.rows();
  // Each identity is a product of computed factors: its residual is round-off times the size of the factors
  // and, where T^-1 enters, times the condition number that limits T^-1's accuracy. 100 eps covers the
  // accumulation over the 2n-term inner products with a margin; a wrong basis gives O(1) residuals.
  const double tol = 100 * eps;
  const MatX V2tC = re.V2.transpose() * lin.C;
  INFO("V2^T C " << V2tC.norm() / lin.C.norm());
  CHECK(V2tC.norm() <= tol * lin.C.norm());
  const MatX GV2 = re.Gamma * re.V2;
  INFO("Gamma V2 " << GV2.norm() / re.Gamma.norm());
  CHECK(GV2.norm() <= tol * re.Gamma.norm());
  const double kT = re.T_equilibrated_condition;
  const MatX DW2 = lin.D * re.W2;
  INFO("D W2 " << DW2.norm() / (lin.D.norm() * re.W2.norm()) << ", cond(T equilibrated) " << kT);
  CHECK(DW2.norm() <= tol * kT * lin.D.norm() * re.W2.norm());
  const MatX V2tW2 = re.V2.transpose() * re.W2;
  INFO("V2^T W2 - I " << (V2tW2 - MatX::Identity(re.reduced_dim, re.reduced_dim)).norm());
  CHECK((V2tW2 - MatX::Identity(re.reduced_dim, re.reduced_dim)).norm() <= tol * kT);
  // T T^-1 = I: T^-1 is accurate to eps cond(That); T's rows have norms up to 1 and T^-1's columns up to
  // ||T^-1||, so the residual is bounded by eps cond(That) ||T|| ||T^-1|| / cond(That) ~ eps cond(T).
  const MatX TTi = re.T * re.Tinv - MatX::Identity(s, s);
  INFO("T T^-1 - I " << TTi.norm() << ", cond(T) " << re.T_condition);
  CHECK(TTi.norm() <= tol * re.T_condition);
  CHECK(re.T_condition > 1);  // the check above is not vacuous: T really is ill-conditioned
  // Basis-independent and SVD-free: Abar's eigenvalues are eigenvalues of the full-coordinate dynamics
  // with the multiplier eliminated (A + C L_x, which leaves the manifold invariant).
  const MatX DA = lin.D * lin.A;
  const MatX Lx = -(DA * lin.C).fullPivLu().solve(DA * lin.A);
  const MatX Ac = lin.A + lin.C * Lx;
  const Eigen::VectorXcd full = Ac.eigenvalues(), red = re.Abar.eigenvalues();
  for (Eigen::Index i = 0; i < red.size(); ++i) {
    double best = 1e300;
    for (Eigen::Index j = 0; j < full.size(); ++j) best = std::min(best, std::abs(red[i] - full[j]));
    // Eigenvalues near 1 of a non-normal matrix: accurate to about sqrt(eps) at worst (a Jordan-like pair of
    // the double integrator along the surface); 1e-6 is well below the dt-spacing of the modes (~1e-3).
    INFO("eigenvalue " << red[i] << " nearest full " << best);
    CHECK(best <= 1e-6);
  }
}

// Theorem 2 (rolled out on the full linear DAE) against the dense least-squares optimum: costs, controls,
// multipliers, states and the multiplier eq. 22 predicts. Returns both solutions for further checks.
DenseComparison check_theorem2_against_dense(const DenseProblem& p, const ControlLaw& control,
                                             const MultiplierPrediction& predicted_lambda, double control_tol,
                                             double x_scale) {
  const VecX x_init = state_on_manifold(p, x_scale);
  const DenseSolution dense = solve_dense(p, x_init);
  const DenseSolution th = theorem2_rollout(control, p, x_init);
  // Costs: the rollout cost of the Riccati law against the dense optimum. Both are sums of the same
  // O(N) non-negative terms; 1e-9 relative is the bound, far above the ~1e-12 actually seen and far
  // below the O(1e-3 .. 1) excess of any wrong gain (see Eq31TerminalTermIsTheOptimum).
  INFO("cost dense " << dense.cost << ", Theorem 2 " << th.cost << ", rel " << (th.cost - dense.cost) / dense.cost);
  CHECK(std::abs(th.cost - dense.cost) <= 1e-9 * dense.cost);
  const double umax = max_abs(dense.u), du = max_diff(th.u, dense.u);
  INFO("controls: max |u| " << umax << ", max diff / max |u| " << du / umax);
  CHECK(du <= control_tol * umax);
  // Multipliers are basis-independent too. lambda = lambda0 + delta lambda, and the regulator may drive it
  // to ~0 (the printed cost removes the force), so its scale is max(|lambda0|, |lambda|); it follows the
  // controls through Ebar (|Ebar| |u| ~ |lambda0|), hence the controls' relative tolerance.
  const double lmax = std::max(max_abs(dense.lambda), p.lambda0.cwiseAbs().maxCoeff());
  const double dl = max_diff(th.lambda, dense.lambda);
  INFO("multipliers: scale " << lmax << ", max diff / scale " << dl / lmax);
  CHECK(dl <= control_tol * lmax);
  // Full states: the same, on the scale of the state's excursion from x0.
  std::vector<VecX> dxd, dxt;
  for (int k = 0; k <= p.N; ++k) {
    dxd.push_back(dense.x[k] - p.x0);
    dxt.push_back(th.x[k] - p.x0);
  }
  INFO("states: max diff / max |x - x0| " << max_diff(dxt, dxd) / max_abs(dxd));
  CHECK(max_diff(dxt, dxd) <= control_tol * max_abs(dxd));
  // The multiplier Theorem 2 predicts (eq. 22) is the one the DAE produces.
  double pred = 0;
  for (int k = 0; k < p.N; ++k)
    pred = std::max(pred, (predicted_lambda(th.x[k], th.u[k]) - th.lambda[k]).cwiseAbs().maxCoeff());
  INFO("eq. 22 vs DAE multiplier " << pred / lmax);
  CHECK(pred <= 1e-9 * lmax);
  return {p, dense, th};
}

}  // namespace finger_lq::test
