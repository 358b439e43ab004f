// The non-template part of Theorem 2 (eqs. 23-31): weights, reduced cost, Riccati sweep, steady state.
// Compiled once here: the dense decompositions (LLT, PartialPivLU, EigenSolver) stay out of the headers.
#include "finger_lq/control/constrained_lq.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace finger_lq {

namespace detail {
void require_weight(const MatX& X, Eigen::Index n, bool definite, const char* where, const char* field) {
  detail::require(X.rows() == n && X.cols() == n,
                  std::string(where) + ": " + field + " must be " + std::to_string(n) + " x " + std::to_string(n) +
                      ", got " + std::to_string(X.rows()) + " x " + std::to_string(X.cols()),
                  field);
  detail::require_finite(X, where, field);
  const Scalar scale = X.cwiseAbs().maxCoeff();
  // Symmetric to round-off of a matrix assembled in double precision.
  detail::require((X - X.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale,
                  std::string(where) + ": " + field + " must be symmetric", field);
  if (n == 0) return;
  const Eigen::SelfAdjointEigenSolver<MatX> es(X, Eigen::EigenvaluesOnly);
  const Scalar lmin = es.eigenvalues()(0), lmax = es.eigenvalues()(n - 1);
  if (definite) {
    detail::require(
        lmin > 1e-14 * std::abs(lmax) && lmin > 0,
        std::string(where) + ": " + field + " must be positive definite, got smallest eigenvalue " + detail::fmt(lmin),
        field);
  } else {
    // Positive semi-definite: negative eigenvalues only at the round-off level of the largest.
    detail::require(lmin >= -1e-12 * std::max(std::abs(lmax), Scalar(0)),
                    std::string(where) + ": " + field + " must be positive semi-definite, got smallest eigenvalue " +
                        detail::fmt(lmin),
                    field);
  }
}

void require_optional_vector(const VecX& v, Eigen::Index n, const char* where, const char* field) {
  if (v.size() == 0) return;
  if (v.size() != n)
    throw InvalidArgument(std::string(where) + ": " + field + " must be empty (the default) or have size " +
                              std::to_string(n) + ", got " + std::to_string(v.size()),
                          field);
  detail::require_finite(v, where, field);
}
}  // namespace detail

ReducedContinuousModel reduce_continuous(const DaeRealisation& re, const MatX& F_x, const MatX& F_u, Scalar dt) {
  for (std::size_t i = 0; i < re.degrees.sigma.size(); ++i)
    if (re.degrees.sigma[i] != 2)
      throw NumericalError("reduce_continuous: the reduced continuous model needs constraint relative degree 2 "
                           "(a constraint on positions), got sigma_" +
                           std::to_string(i) + " = " + std::to_string(re.degrees.sigma[i]));
  ReducedContinuousModel m;
  m.F = re.V2.transpose() * F_x * re.W2;
  m.G = re.V2.transpose() * F_u;
  m.exact = discretise(m.F, m.G, dt, Discretisation::ZeroOrderHold);
  return m;
}

namespace {
Scalar spectral_radius(const MatX& A) {
  if (A.rows() == 0) return 0;
  const Eigen::EigenSolver<MatX> es(A, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}
}  // namespace

LoopCheck check_loop(const MatX& Kx, const MatX& A, const MatX& B, const DiscreteLinearModel& exact) {
  LoopCheck c;
  c.spectral_radius = spectral_radius(exact.A - exact.B * Kx);
  c.design_model_spectral_radius = spectral_radius(A - B * Kx);
  return c;
}

ConstrainedLqSettings ConstrainedLqSettings::paper(int n, int m, Scalar dt, int horizon) {
  detail::require(n >= 1 && m >= 1, "ConstrainedLqSettings::paper: n and m must be >= 1");
  ConstrainedLqSettings s;
  s.linearisation.dt = dt;
  s.horizon = horizon;
  s.Q = MatX::Zero(2 * n, 2 * n);
  s.Qf = MatX::Identity(2 * n, 2 * n);
  s.P = dt * 1e-3 * MatX::Identity(m, m);
  s.R = dt * 1e-4 * MatX::Identity(n, n);
  return s;
}

void ConstrainedLqSettings::validate(int n, int m) const {
  const char* w = "ConstrainedLqSettings";
  linearisation.validate();
  realisation.validate();
  detail::require(horizon >= 1, std::string(w) + ": horizon must be >= 1, got " + std::to_string(horizon), "horizon");
  detail::require_weight(Q, 2 * n, false, w, "Q");
  detail::require_weight(Qf, 2 * n, false, w, "Qf");
  detail::require_weight(P, m, false, w, "P");
  detail::require_weight(R, n, true, w, "R");
  detail::require_optional_vector(x_star, 2 * n, w, "x_star");
  detail::require_optional_vector(x_ref, 2 * n, w, "x_ref");
  detail::require_optional_vector(lambda_ref, m, w, "lambda_ref");
  detail::require_optional_vector(u_ref, n, w, "u_ref");
  detail::require(!(u_ref_at_equilibrium && u_ref.size()),
                  std::string(w) + ": u_ref must be empty with u_ref_at_equilibrium (the design sets it to u0)");
  detail::require(dare_max_iterations >= 1,
                  std::string(w) + ": dare_max_iterations must be >= 1, got " + std::to_string(dare_max_iterations),
                  "dare_max_iterations");
  detail::require(std::isfinite(dare_tolerance) && dare_tolerance > 0,
                  std::string(w) + ": dare_tolerance must be > 0, got " + detail::fmt(dare_tolerance),
                  "dare_tolerance");
}

ReducedCost reduce_cost(const DaeRealisation& re, const VecX& x0, const VecX& lambda0, const VecX& u0,
                        const ConstrainedLqSettings& s) {
  const VecX x_star = s.x_star.size() ? s.x_star : x0;
  const VecX dx = s.x_ref.size() ? VecX(x0 - s.x_ref) : x0;
  const VecX dl = s.lambda_ref.size() ? VecX(lambda0 - s.lambda_ref) : lambda0;
  const VecX du = s.u_ref.size() ? VecX(u0 - s.u_ref) : u0;
  ReducedCost c;
  c.x_star = x_star;
  c.xbar0 = re.W2.transpose() * s.Q * dx + re.Dbar.transpose() * s.P * dl;
  c.ubar0 = s.R * du + re.Ebar.transpose() * s.P * dl;
  c.Qbar = re.W2.transpose() * s.Q * re.W2 + re.Dbar.transpose() * s.P * re.Dbar;
  c.Qbar = (0.5 * (c.Qbar + c.Qbar.transpose())).eval();
  c.Pbar = re.Dbar.transpose() * s.P * re.Ebar;
  c.Rbar = s.R + re.Ebar.transpose() * s.P * re.Ebar;
  c.Rbar = (0.5 * (c.Rbar + c.Rbar.transpose())).eval();
  c.Qbar_f = re.W2.transpose() * s.Qf * re.W2;
  c.Qbar_f = (0.5 * (c.Qbar_f + c.Qbar_f.transpose())).eval();
  c.v_N = re.W2.transpose() * s.Qf * (x0 - x_star);  // eq. 31 (see the header note on eqs. 23, 34)
  const Eigen::LLT<MatX> rllt(c.Rbar);
  if (rllt.info() != Eigen::Success)
    throw NumericalError("reduce_cost: Rbar = R + Ebar^T P Ebar is not positive definite", "Rbar");
  c.Rbar_inv_PbarT = rllt.solve(c.Pbar.transpose());
  c.calA = re.Abar - re.Bbar * c.Rbar_inv_PbarT;  // eq. 30
  c.calQ = c.Qbar - c.Pbar * c.Rbar_inv_PbarT;    // eq. 30
  c.calQ = (0.5 * (c.calQ + c.calQ.transpose())).eval();
  c.stage_constant = 0.5 * (dx.dot(s.Q * dx) + dl.dot(s.P * dl) + du.dot(s.R * du));
  c.terminal_constant = 0.5 * (x0 - x_star).dot(s.Qf * (x0 - x_star));
  return c;
}

RiccatiSequence solve_riccati(const MatX& Abar, const MatX& Bbar, const ReducedCost& c, int N, bool use_eq28_form) {
  detail::require(N >= 1, "solve_riccati: N must be >= 1, got " + std::to_string(N));
  detail::require(Abar.rows() == c.calA.rows() && Bbar.rows() == Abar.rows() && Bbar.cols() == c.Rbar.rows(),
                  "solve_riccati: Abar (nr x nr), Bbar (nr x n) must match the reduced cost");
  RiccatiSequence r;
  const size_t NN = static_cast<size_t>(N);
  r.S.resize(NN + 1);
  r.v.resize(NN + 1);
  r.c.resize(NN + 1);
  r.K.resize(NN);
  r.Kv.resize(NN);
  r.Ku.resize(NN);
  r.Kx.resize(NN);
  r.feedforward.resize(NN);
  r.S[NN] = c.Qbar_f;  // eq. 31
  r.v[NN] = c.v_N;     // eq. 31
  r.c[NN] = c.terminal_constant;
  for (int k = N - 1; k >= 0; --k) {
    const size_t i = static_cast<size_t>(k);
    const MatX& Sn = r.S[i + 1];
    const VecX& vn = r.v[i + 1];
    const MatX SB = Sn * Bbar;
    const MatX Hk = (Bbar.transpose() * SB + c.Rbar).eval();
    const Eigen::LLT<MatX> llt(0.5 * (Hk + Hk.transpose()));
    if (llt.info() != Eigen::Success)
      throw NumericalError(
          "solve_riccati: Bbar^T S_{k+1} Bbar + Rbar is not positive definite at k = " + std::to_string(k),
          "Bbar^T S_{k+1} Bbar + Rbar");
    r.Ku[i] = llt.solve(MatX::Identity(Hk.rows(), Hk.cols()));  // eq. 27
    r.Kv[i] = llt.solve(Bbar.transpose());                      // eq. 26
    r.K[i] = llt.solve(SB.transpose() * c.calA);                // eq. 25
    r.Kx[i] = r.K[i] + c.Rbar_inv_PbarT;
    const MatX Acl = c.calA - Bbar * r.K[i];
    // Eq. 28, S_k = calA^T S_{k+1} (calA - Bbar K) + calQ, evaluated in its equal "Joseph" form
    // (calA - Bbar K)^T S_{k+1} (calA - Bbar K) + K^T Rbar K + calQ (use Bbar^T S_{k+1} (calA - Bbar K) = Rbar K):
    // a sum of PSD terms, so no cancellation when S_k << S_{k+1} (the paper's weights: S_N ~ 1, S_0 ~ 1e-7).
    const MatX Sk = use_eq28_form ? MatX(c.calA.transpose() * Sn * Acl + c.calQ)
                                  : MatX(Acl.transpose() * Sn * Acl + r.K[i].transpose() * c.Rbar * r.K[i] + c.calQ);
    r.S[i] = 0.5 * (Sk + Sk.transpose());
    r.v[i] = Acl.transpose() * vn - r.Kx[i].transpose() * c.ubar0 + c.xbar0;  // eq. 29
    r.feedforward[i] = r.Kv[i] * vn + r.Ku[i] * c.ubar0;
    const VecX qu = c.ubar0 + Bbar.transpose() * vn;
    r.c[i] = r.c[i + 1] + c.stage_constant - 0.5 * qu.dot(llt.solve(qu));
  }
  return r;
}

SteadyStateLq solve_steady_state(const MatX& Abar, const MatX& Bbar, const ReducedCost& c, int max_iterations,
                                 Scalar tolerance) {
  SteadyStateLq ss;
  const Eigen::Index nr = Abar.rows();
  const MatX I = MatX::Identity(nr, nr);
  const Eigen::LLT<MatX> rllt(c.Rbar);
  MatX Ak = c.calA;
  MatX Gk = Bbar * rllt.solve(Bbar.transpose());
  Gk = (0.5 * (Gk + Gk.transpose())).eval();
  MatX Hk = c.calQ;
  bool converged = false;
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::PartialPivLU<MatX> lu(I + Gk * Hk);
    const MatX WA = lu.solve(Ak);  // (I + G H)^-1 A
    const MatX WG = lu.solve(Gk);  // (I + G H)^-1 G
    const MatX Hn = Hk + Ak.transpose() * Hk * WA;
    const MatX Gn = Gk + Ak * WG * Ak.transpose();
    Ak = (Ak * WA).eval();
    const Scalar change = (Hn - Hk).norm();
    Hk = 0.5 * (Hn + Hn.transpose());
    Gk = 0.5 * (Gn + Gn.transpose());
    ss.iterations = it + 1;
    if (!Hk.allFinite()) break;
    if (change <= tolerance * std::max(Hk.norm(), std::numeric_limits<Scalar>::min())) {
      converged = true;
      break;
    }
  }
  ss.S = Hk;
  if (!converged || !Hk.allFinite()) {
    ss.status = SteadyStateStatus::NotConverged;
    return ss;
  }
  // Doubling works with (I + G H)^-1, ill-conditioned when Rbar is small (G = Bbar Rbar^-1 Bbar^T): its S can
  // miss the DARE by ~1e-7 relative. Two Newton-Hewer steps (a Lyapunov solve, Kronecker form, nr^2 unknowns)
  // restore round-off accuracy when the closed loop is stable; otherwise the doubling result is kept.
  for (int newton = 0; newton < 2; ++newton) {
    const MatX Hn = Bbar.transpose() * ss.S * Bbar + c.Rbar;
    const Eigen::LLT<MatX> hl(0.5 * (Hn + Hn.transpose()));
    const MatX Kn = hl.solve(Bbar.transpose() * ss.S * c.calA);
    const MatX Acl = c.calA - Bbar * Kn;
    if (!(Acl.eigenvalues().cwiseAbs().maxCoeff() < 1)) break;
    const MatX rhs = c.calQ + Kn.transpose() * c.Rbar * Kn;
    MatX kron(nr * nr, nr * nr);  // vec(Acl^T S Acl) = (Acl^T kron Acl^T) vec(S) (column-major vec)
    for (Eigen::Index i = 0; i < nr; ++i)
      for (Eigen::Index j = 0; j < nr; ++j) kron.block(i * nr, j * nr, nr, nr) = Acl(j, i) * Acl.transpose();
    const VecX vecS =
        (MatX::Identity(nr * nr, nr * nr) - kron).partialPivLu().solve(Eigen::Map<const VecX>(rhs.data(), nr * nr));
    const MatX Snew = Eigen::Map<const MatX>(vecS.data(), nr, nr);
    if (!Snew.allFinite()) break;
    ss.S = 0.5 * (Snew + Snew.transpose());
  }
  const MatX Hs = Bbar.transpose() * ss.S * Bbar + c.Rbar;
  const Eigen::LLT<MatX> llt(0.5 * (Hs + Hs.transpose()));
  ss.K = llt.solve(Bbar.transpose() * ss.S * c.calA);
  ss.Kx = ss.K + c.Rbar_inv_PbarT;
  const MatX Acl = Abar - Bbar * ss.Kx;
  ss.spectral_radius = spectral_radius(Acl);
  if (!(ss.spectral_radius < 1)) {
    ss.status = SteadyStateStatus::NotStabilising;
    return ss;
  }
  // v = (calA - Bbar K)^T v - Kx^T ubar0 + xbar0, and calA - Bbar K = Abar - Bbar Kx.
  ss.v = (I - Acl.transpose()).partialPivLu().solve(c.xbar0 - ss.Kx.transpose() * c.ubar0);
  ss.feedforward = llt.solve(Bbar.transpose() * ss.v + c.ubar0);
  ss.status = SteadyStateStatus::Converged;
  return ss;
}

}  // namespace finger_lq
