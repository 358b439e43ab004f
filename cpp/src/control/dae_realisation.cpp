// The realisation of eqs. 21-22 (JacobiSVD of Gamma, T^-1 by FullPivLU), compiled once.
#include "finger_lq/control/dae_realisation.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <string>

namespace finger_lq {

void RealisationSettings::validate() const {
  detail::require(std::isfinite(rank_tolerance) && rank_tolerance > 0 && rank_tolerance < 1,
                  "RealisationSettings: rank_tolerance must lie in (0, 1), got " + detail::fmt(rank_tolerance),
                  "rank_tolerance");
  detail::require(std::isfinite(zero_tolerance) && zero_tolerance > 0 && zero_tolerance < 1,
                  "RealisationSettings: zero_tolerance must lie in (0, 1), got " + detail::fmt(zero_tolerance),
                  "zero_tolerance");
}

DaeRealisation realise_dae(const MatX& A, const MatX& B, const MatX& C, const MatX& D,
                           const RealisationSettings& settings) {
  settings.validate();
  const char* w = "realise_dae";
  DaeRealisation out;
  out.degrees = relative_degrees(A, B, C, D, settings.zero_tolerance);  // checks sizes, sigma <= r
  const Eigen::Index s = A.rows(), m = D.rows();
  const int q = out.degrees.sigma_sum();
  if (q >= s)
    throw InvalidArgument(std::string(w) + ": sum of sigma_i must be < the state dimension " + std::to_string(s) +
                          ", got " + std::to_string(q) + " (no reduced state left)");
  out.reduced_dim = static_cast<int>(s - q);

  // Gamma, T's constraint rows, G, H, L from the powers D_i A^j.
  out.Gamma.resize(q, s);
  out.T.resize(s, s);
  out.G.resize(m, m);
  out.H.resize(m, s);
  out.L.resize(m, B.cols());
  out.Gamma.topRows(m) = C.transpose();
  Eigen::Index g = m, t = 0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const int sigma = out.degrees.sigma[static_cast<size_t>(i)];
    MatX row = D.row(i);  // D_i A^j
    for (int j = 0; j < sigma; ++j) {
      if (j <= sigma - 2) out.Gamma.row(g++) = row;
      out.T.row(t++) = row;
      if (j == sigma - 1) {
        out.G.row(i) = row * C;
        out.L.row(i) = row * B;
      }
      row = (row * A).eval();
    }
    out.H.row(i) = row;  // D_i A^sigma_i
  }

  const Eigen::JacobiSVD<MatX> svd(out.Gamma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  out.U = svd.matrixU();
  out.singular_values = svd.singularValues();
  int rank = 0;
  for (Eigen::Index i = 0; i < out.singular_values.size(); ++i)
    if (out.singular_values[i] > settings.rank_tolerance * out.singular_values[0]) ++rank;
  if (rank < q)
    throw NumericalError(std::string(w) + ": Gamma must have full row rank sum(sigma_i) = " + std::to_string(q) +
                             ", got rank " + std::to_string(rank) + " (rank_tolerance " +
                             detail::fmt(settings.rank_tolerance) + ")",
                         "Gamma", rank, static_cast<int>(q));
  out.V1 = svd.matrixV().leftCols(q);
  out.V2 = svd.matrixV().rightCols(out.reduced_dim);
  out.T.bottomRows(out.reduced_dim) = out.V2.transpose();

  // T^-1 from the row-equilibrated T = S That (S = diag of row norms): T^-1 = That^-1 S^-1. The constraint
  // rows carry dt^j and V2^T rows have norm 1, so equilibrating removes the scale part of cond(T) (1e7 -> 1e3
  // for the paper's finger); W2 = T^-1 [0; I] does not depend on the scaling of the first q rows at all.
  const VecX row_norms = out.T.rowwise().norm();
  if (!(row_norms.minCoeff() > 0))
    throw NumericalError(std::string(w) + ": T has a zero row (a constraint row D_i A^j vanishes)", "T");
  const MatX That = row_norms.cwiseInverse().asDiagonal() * out.T;
  const Eigen::JacobiSVD<MatX> tsvd(out.T);
  const Scalar tmax = tsvd.singularValues()(0), tmin = tsvd.singularValues()(s - 1);
  out.T_condition = tmin > 0 ? tmax / tmin : std::numeric_limits<Scalar>::infinity();
  const Eigen::JacobiSVD<MatX> thsvd(That);
  const Scalar hmax = thsvd.singularValues()(0), hmin = thsvd.singularValues()(s - 1);
  out.T_equilibrated_condition = hmin > 0 ? hmax / hmin : std::numeric_limits<Scalar>::infinity();
  if (!(out.T_equilibrated_condition < 1e14))
    throw NumericalError(std::string(w) +
                             ": T is singular to working precision (condition number of the "
                             "row-equilibrated T " +
                             detail::fmt(out.T_equilibrated_condition) + ")",
                         "T");
  const Eigen::FullPivLU<MatX> tlu(That);
  out.Tinv = tlu.inverse() * row_norms.cwiseInverse().asDiagonal();
  out.W1 = out.Tinv.leftCols(q);
  out.W2 = out.Tinv.rightCols(out.reduced_dim);

  const Eigen::FullPivLU<MatX> glu(out.G);
  if (glu.rank() < m)
    throw NumericalError(std::string(w) + ": G = [D_i A^(sigma_i-1) C] must have rank m = " + std::to_string(m) +
                             ", got rank " + std::to_string(glu.rank()),
                         "G", static_cast<int>(glu.rank()), static_cast<int>(m));
  out.Abar = out.V2.transpose() * A * out.W2;
  out.Bbar = out.V2.transpose() * B;
  out.Dbar = -glu.solve(out.H * out.W2);
  out.Ebar = -glu.solve(out.L);
  return out;
}

}  // namespace finger_lq
