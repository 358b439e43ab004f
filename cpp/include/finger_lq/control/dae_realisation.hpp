#pragma once
//! The state-space realisation (21)-(22) of the linearised DAE (19)-(20) (section III.B, after [7]).
//!
//! Gamma = [C^T; D_1; ...; D_1 A^(sigma_1-2); ...; D_m; ...; D_m A^(sigma_m-2)]  (sum sigma x 2n)
//! Gamma = U [Sigma 0] [V1 V2]^T (JacobiSVD, full V): V2 (2n x 2n - sum sigma) spans the null space of Gamma,
//! so V2^T C = 0. T = [D_1; ...; D_1 A^(sigma_1-1); ...; D_m A^(sigma_m-1); V2^T] (2n x 2n), T^-1 = [W1 W2].
//! On the constraint manifold D_i A^j delta x = 0 (j < sigma_i), so delta x = W2 xbar with xbar = V2^T delta x,
//!   xbar_{k+1}       = Abar xbar_k + Bbar delta u_k,       Abar = V2^T A W2, Bbar = V2^T B      (21)
//!   delta lambda_k   = Dbar xbar_k + Ebar delta u_k,       Dbar = -G^-1 H W2, Ebar = -G^-1 L    (22)
//! with G = [D_i A^(sigma_i-1) C]_i, H = [D_i A^(sigma_i)]_i, L = [D_i A^(sigma_i-1) B]_i (m rows each): the
//! multiplier that keeps D_i A^(sigma_i-1) delta x_{k+1} = 0. (The paper writes (21) in delta x-tilde; it is
//! the reduced state xbar, problem.md.) V2 is defined only up to a rotation of its columns: W2 V2^T (the
//! projector onto the manifold), Abar's eigenvalues, controls and costs do not depend on it.
#include <Eigen/LU>
#include <Eigen/SVD>
#include <string>
#include <vector>

#include "finger_lq/control/relative_degree.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! Settings of the realisation.
struct RealisationSettings {
  //! Singular values of Gamma below rank_tolerance * (largest singular value) count as zero. Gamma must have
  //! full row rank sum(sigma_i); the paper's finger has s_min / s_max ~ 5e-4 (D carries dt, C does not).
  Scalar rank_tolerance = 1e-10;
  //! Relative zero test of the relative degrees (see relative_degree.hpp).
  Scalar zero_tolerance = 1e-10;

  void validate() const {
    detail::require(std::isfinite(rank_tolerance) && rank_tolerance > 0 && rank_tolerance < 1,
                    "RealisationSettings: rank_tolerance must lie in (0, 1), got " + detail::fmt(rank_tolerance));
    detail::require(std::isfinite(zero_tolerance) && zero_tolerance > 0 && zero_tolerance < 1,
                    "RealisationSettings: zero_tolerance must lie in (0, 1), got " + detail::fmt(zero_tolerance));
  }
};

//! Every matrix of the realisation (eqs. 21-22). Sizes: s = 2n states, n controls, m constraints,
//! q = sum sigma_i, nr = s - q reduced states.
struct DaeRealisation {
  RelativeDegrees degrees;  //!< r_i, sigma_i (Definitions 1-2)
  int reduced_dim = 0;      //!< nr = 2n - sum sigma_i
  MatX Gamma;               //!< [C^T; D_i A^j (j <= sigma_i - 2)] (q x s)
  MatX U;                   //!< left singular vectors of Gamma (q x q)
  VecX singular_values;     //!< Sigma of Gamma (q)
  MatX V1;                  //!< right singular vectors of the non-zero singular values (s x q)
  MatX V2;                  //!< null-space basis of Gamma (s x nr), orthonormal columns
  MatX T;                   //!< [D_i A^j (j <= sigma_i - 1); V2^T] (s x s)
  MatX Tinv;                //!< T^-1 = [W1 W2] (s x s)
  MatX W1;                  //!< first q columns of T^-1 (s x q)
  MatX W2;                  //!< last nr columns of T^-1 (s x nr): delta x = W2 xbar on the manifold
  Scalar T_condition = 0;   //!< 2-norm condition number of T (large: D carries dt, and D, D A are nearly parallel)
  Scalar T_equilibrated_condition = 0;  //!< condition number of T with unit rows (what limits T^-1's accuracy)
  MatX G;                   //!< [D_i A^(sigma_i-1) C] (m x m), invertible
  MatX H;                   //!< [D_i A^(sigma_i)] (m x s)
  MatX L;                   //!< [D_i A^(sigma_i-1) B] (m x n)
  MatX Abar;                //!< V2^T A W2 (nr x nr)
  MatX Bbar;                //!< V2^T B (nr x n)
  MatX Dbar;                //!< -G^-1 H W2 (m x nr)
  MatX Ebar;                //!< -G^-1 L (m x n)
};

//! Builds the realisation (21)-(22) of (A (s x s), B (s x n), C (s x m), D (m x s)).
//! Throws InvalidArgument for bad sizes, sigma_i > r_i or bad settings; NumericalError (naming the rank)
//! if Gamma does not have full row rank, T is singular or G is singular.
inline DaeRealisation realise_dae(const MatX& A, const MatX& B, const MatX& C, const MatX& D,
                                  const RealisationSettings& settings = {}) {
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
                         detail::fmt(settings.rank_tolerance) + ")");
  out.V1 = svd.matrixV().leftCols(q);
  out.V2 = svd.matrixV().rightCols(out.reduced_dim);
  out.T.bottomRows(out.reduced_dim) = out.V2.transpose();

  // T^-1 from the row-equilibrated T = S That (S = diag of row norms): T^-1 = That^-1 S^-1. The constraint
  // rows carry dt^j and V2^T rows have norm 1, so equilibrating removes the scale part of cond(T) (1e7 -> 1e3
  // for the paper's finger); W2 = T^-1 [0; I] does not depend on the scaling of the first q rows at all.
  const VecX row_norms = out.T.rowwise().norm();
  if (!(row_norms.minCoeff() > 0))
    throw NumericalError(std::string(w) + ": T has a zero row (a constraint row D_i A^j vanishes)");
  const MatX That = row_norms.cwiseInverse().asDiagonal() * out.T;
  const Eigen::JacobiSVD<MatX> tsvd(out.T);
  const Scalar tmax = tsvd.singularValues()(0), tmin = tsvd.singularValues()(s - 1);
  out.T_condition = tmin > 0 ? tmax / tmin : std::numeric_limits<Scalar>::infinity();
  const Eigen::JacobiSVD<MatX> thsvd(That);
  const Scalar hmax = thsvd.singularValues()(0), hmin = thsvd.singularValues()(s - 1);
  out.T_equilibrated_condition = hmin > 0 ? hmax / hmin : std::numeric_limits<Scalar>::infinity();
  if (!(out.T_equilibrated_condition < 1e14))
    throw NumericalError(std::string(w) + ": T is singular to working precision (condition number of the "
                         "row-equilibrated T " + detail::fmt(out.T_equilibrated_condition) + ")");
  const Eigen::FullPivLU<MatX> tlu(That);
  out.Tinv = tlu.inverse() * row_norms.cwiseInverse().asDiagonal();
  out.W1 = out.Tinv.leftCols(q);
  out.W2 = out.Tinv.rightCols(out.reduced_dim);

  const Eigen::FullPivLU<MatX> glu(out.G);
  if (glu.rank() < m)
    throw NumericalError(std::string(w) + ": G = [D_i A^(sigma_i-1) C] must have rank m = " + std::to_string(m) +
                         ", got rank " + std::to_string(glu.rank()));
  out.Abar = out.V2.transpose() * A * out.W2;
  out.Bbar = out.V2.transpose() * B;
  out.Dbar = -glu.solve(out.H * out.W2);
  out.Ebar = -glu.solve(out.L);
  return out;
}

}  // namespace finger_lq
