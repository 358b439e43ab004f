#pragma once
//! The singular values of a small matrix, compiled once (finger_lq: the loader's fuzz build, which links
//! finger_lq_base alone, does not compile it).
//!
//! For rank decisions made at setup or on an error path (a constraint Jacobian's rank): not for a
//! real-time loop (it allocates). One compiled function instead of a JacobiSVD of every size in every
//! file that instantiates a caller (and without GCC's false -Wmaybe-uninitialized inside Eigen's SVD of
//! a 1 x n matrix).
#include "finger_lq/fwd.hpp"

namespace finger_lq::detail {

//! The singular values of m, largest first (min(rows, cols) of them; JacobiSVD).
VecX singular_values(const Eigen::Ref<const MatX>& m);

//! How many singular values of m exceed threshold.
int count_singular_values_above(const Eigen::Ref<const MatX>& m, Scalar threshold);

}  // namespace finger_lq::detail
