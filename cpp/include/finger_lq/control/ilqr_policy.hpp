#pragma once
//! The locally optimal feedback law of an iLQR solution, u(x, k) = u_k - K_k (x - x_k)
//! (Theorem 1's feedback form, eq. 10 at convergence), for use inside a simulation loop.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! A time-varying affine feedback policy on a grid of N steps of dt. Copies what it needs from
//! an IlqrResult at construction; `feedback` is noexcept and allocation-free for fixed sizes.
template <int NX, int NU>
class FeedbackPolicy {
 public:
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatUS = Mat<NU, NX>;

  //! From a solver result (x: N+1 states, u: N controls, K: N gains, dt > 0). InvalidArgument if
  //! the result is empty or inconsistent.
  explicit FeedbackPolicy(const IlqrResult<NX, NU>& result);

  //! Saturates the output into lower <= u <= upper (nu each).
  void set_control_bounds(const VecU& lower, const VecU& upper);

  int horizon() const { return static_cast<int>(u_.size()); }
  int nx() const { return static_cast<int>(x_[0].size()); }
  int nu() const { return static_cast<int>(u_[0].size()); }
  Scalar dt() const { return dt_; }

  //! The step index for time t [s] from the start: floor(t / dt), clamped into [0, N-1].
  int index_at(Scalar t) const noexcept {
    const Scalar q = std::floor(t / dt_ + 1e-9);  // 1e-9 steps: t = k dt computed in floating point maps to k
    if (!(q > 0)) return 0;
    return q >= horizon() - 1 ? horizon() - 1 : static_cast<int>(q);
  }

  //! u(x, k) = u_k - K_k (x - x_k) [N m] (nu); k is clamped into [0, N-1], the output into the bounds.
  VecU feedback(const VecS& x, int k) const noexcept {
    VecU out(nu());
    feedback(x, k, out);
    return out;
  }
  //! As feedback(x, k), written into `out` (nu).
  void feedback(const VecS& x, int k, VecU& out) const noexcept;
  //! feedback(x, index_at(t)).
  VecU feedback_at_time(const VecS& x, Scalar t) const noexcept { return feedback(x, index_at(t)); }

  const std::vector<VecS>& states() const { return x_; }
  const std::vector<VecU>& controls() const { return u_; }
  const std::vector<MatUS>& gains() const { return K_; }

 private:
  std::vector<VecS> x_;   // nominal states (N+1, nx)
  std::vector<VecU> u_;   // nominal controls [N m] (N, nu)
  std::vector<MatUS> K_;  // gains (N, nu x nx)
  Scalar dt_;             // step [s]
  VecU lower_, upper_;    // output saturation [N m] (nu)
};

// FeedbackPolicy: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int NX, int NU>
FeedbackPolicy<NX, NU>::FeedbackPolicy(const IlqrResult<NX, NU>& result)
    : x_(result.x), u_(result.u), K_(result.K), dt_(result.dt) {
  const std::size_t N = u_.size();
  detail::require(N >= 1, "FeedbackPolicy: the result must have at least one control, got 0");
  detail::require(x_.size() == N + 1 && K_.size() == N,
                  "FeedbackPolicy: the result must have N + 1 states and N gains for N = " + std::to_string(N));
  detail::require(dt_ > 0, "FeedbackPolicy: result.dt must be > 0, got " + detail::fmt(dt_));
  lower_ = VecU::Constant(u_[0].size(), -std::numeric_limits<Scalar>::infinity());
  upper_ = VecU::Constant(u_[0].size(), std::numeric_limits<Scalar>::infinity());
}

template <int NX, int NU>
auto FeedbackPolicy<NX, NU>::set_control_bounds(const VecU& lower, const VecU& upper) -> void {
  detail::require_size(lower.size(), nu(), "FeedbackPolicy::set_control_bounds", "lower");
  detail::require_size(upper.size(), nu(), "FeedbackPolicy::set_control_bounds", "upper");
  detail::require(!(lower.array() > upper.array()).any() && !lower.hasNaN() && !upper.hasNaN(),
                  "FeedbackPolicy::set_control_bounds: need lower <= upper");
  lower_ = lower;
  upper_ = upper;
}

template <int NX, int NU>
auto FeedbackPolicy<NX, NU>::feedback(const VecS& x, int k, VecU& out) const noexcept -> void {
  const int kk = std::min(std::max(k, 0), horizon() - 1);
  out = u_[kk];
  out.noalias() -= K_[kk] * (x - x_[kk]);
  out = out.cwiseMax(lower_).cwiseMin(upper_);
}

//! The finger's iLQR policy for N joints.
template <int N>
using IlqrPolicy = FeedbackPolicy<state_dim(N), N>;

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_POLICY_INSTANTIATIONS(EXTERN, N) EXTERN template class FeedbackPolicy<state_dim(N), N>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_POLICY_INSTANTIATIONS(extern, 3)
FINGER_LQ_POLICY_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
