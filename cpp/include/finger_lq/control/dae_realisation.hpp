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
//! the reduced state xbar, docs/reference_problem.md.) V2 is defined only up to a rotation of its columns: W2 V2^T (the
//! projector onto the manifold), Abar's eigenvalues, controls and costs do not depend on it.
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

  void validate() const;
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
  MatX G;                               //!< [D_i A^(sigma_i-1) C] (m x m), invertible
  MatX H;                               //!< [D_i A^(sigma_i)] (m x s)
  MatX L;                               //!< [D_i A^(sigma_i-1) B] (m x n)
  MatX Abar;                            //!< V2^T A W2 (nr x nr)
  MatX Bbar;                            //!< V2^T B (nr x n)
  MatX Dbar;                            //!< -G^-1 H W2 (m x nr)
  MatX Ebar;                            //!< -G^-1 L (m x n)
};

//! Builds the realisation (21)-(22) of (A (s x s), B (s x n), C (s x m), D (m x s)).
//! Throws InvalidArgument for bad sizes, sigma_i > r_i or bad settings; NumericalError (naming the rank)
//! if Gamma does not have full row rank, T is singular or G is singular.
DaeRealisation realise_dae(const MatX& A, const MatX& B, const MatX& C, const MatX& D,
                           const RealisationSettings& settings = {});

}  // namespace finger_lq
