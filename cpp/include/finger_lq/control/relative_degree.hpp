#pragma once
//! Control and constraint relative degrees of the linearised DAE (19)-(20) (Definitions 1-2):
//!   r_i     = 1 + min { j : D_i A^j B != 0 },   sigma_i = 1 + min { j : D_i A^j C != 0 }.
//!
//! "Is zero" is decided relative to the sizes of the factors, never absolutely: D carries a factor dt, so
//! for the paper's finger ||D A B|| ~ 4e-7 and ||D A C|| ~ 2e-8 (docs/reference_problem.md) although neither is zero. A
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
int relative_degree_row(const MatX& A, const MatX& X, const MatX& Di, Scalar zero_tolerance);
}  // namespace detail

//! Relative degrees of (A (2n x 2n), B (2n x n), C (2n x m), D (m x 2n)) (Definitions 1-2).
//! Throws InvalidArgument for wrong sizes, a zero tolerance outside (0, 1), an infinite constraint
//! relative degree (C never reaches constraint i), or sigma_i > r_i (the realisation (21)-(22) needs
//! sigma_i <= r_i, section III.B).
RelativeDegrees relative_degrees(const MatX& A, const MatX& B, const MatX& C, const MatX& D,
                                 Scalar zero_tolerance = 1e-10);

}  // namespace finger_lq
