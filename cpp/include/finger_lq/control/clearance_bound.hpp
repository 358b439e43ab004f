#pragma once
//! An upper bound on the clearance function c_k(theta) = Phi(H(theta)) + margin_k without the fingertip's
//! trigonometry, from the last c_k computed exactly at the same node.
//!
//! Not in the paper. The free phase's clearance terms (surface_clearance.hpp, clearance_lagrangian.hpp) are zero
//! wherever the fingertip is clear of the surface by a margin, which is most of the swing; yet every rollout and
//! backward pass evaluated the fingertip (three sincos) at every node to find that out: the largest single cost of
//! the paper task's process after the dynamics (perf, BENCHMARKS.md). When theta moves by dtheta, link i's unit
//! vector moves by at most |phi_i - phi_i'| <= sum_{j<=i} |dtheta_j| (phi_i = theta_1 + ... + theta_i), so the
//! fingertip moves by at most sum_j (l_j + ... + l_n) |dtheta_j|, and Phi, affine in p (Constraint: normal p -
//! offset), by |grad Phi| times that:
//!
//!   c_k(theta) <= c_k(theta_seen) + sum_j reach_j |theta_j - theta_seen_j|,   reach_j = |grad Phi| (l_j + ... + l_n).
//!
//! A term that is zero wherever c_k < -slack (or lambda_k + rho c_k < 0) can then return its zero without the
//! fingertip where the bound proves it, and compute itself exactly elsewhere: the same value to the bit either way.
//! The slack, 1e-12 m, is far above the round-off of c (~1e-17 m at 0.1 m), so the test decides only where the
//! exact c is below the threshold by a margin. Sized once (the horizon); no allocation after construction.
#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"

namespace finger_lq {

template <int N>
class ClearanceBound {
 public:
  //! `grad_norm` = |grad_p Phi| of the surface's first row; `horizon` nodes k = 0..horizon-1.
  ClearanceBound(const Chain<N>& chain, Scalar grad_norm, int horizon)
      : n_(chain.dof()),
        reach_(Vec<N>::Zero(chain.dof())),
        c_seen_(static_cast<std::size_t>(std::max(horizon, 1)), std::numeric_limits<Scalar>::quiet_NaN()),
        theta_seen_(c_seen_.size() * static_cast<std::size_t>(chain.dof()), Scalar(0)) {
    Scalar beyond = 0;
    for (int j = n_ - 1; j >= 0; --j) {
      beyond += chain.params().lengths[j];
      reach_[j] = grad_norm * beyond;
    }
  }

  //! An upper bound on c_k at the state x (theta = its head), plus the slack; NaN before node k was remembered
  //! (every comparison with it is false, so no term skips on it).
  template <class State>
  Scalar upper(const State& x, int k) const {
    Scalar bound = c_seen_[k] + kSlack;
    const Scalar* seen = theta_seen_.data() + static_cast<std::size_t>(k) * n_;
    for (int j = 0; j < n_; ++j) bound += reach_[j] * std::abs(x[j] - seen[j]);
    return bound;
  }

  //! Remembers c, computed exactly at x, for node k.
  template <class State>
  void remember(const State& x, int k, Scalar c) {
    c_seen_[k] = c;
    std::copy_n(x.data(), n_, theta_seen_.data() + static_cast<std::size_t>(k) * n_);
  }

  static constexpr Scalar kSlack = Scalar(1e-12);  //!< m (above)

 private:
  int n_;
  Vec<N> reach_;                    // |grad Phi| (l_j + ... + l_n) [m/rad]
  std::vector<Scalar> c_seen_;      // per node: the last exact c_k (NaN: none yet)
  std::vector<Scalar> theta_seen_;  // per node: its theta, n per node
};

}  // namespace finger_lq
