#pragma once
//! A transport delay on the command (issue 18, item 4): the neural path between the controller and the
//! muscle. The command the controller computes at control step k reaches the joints d steps later, at
//! k + d; until the first one arrives the joints get `initial` (e.g. the torque already held at k = 0).
//! A FIFO of d + 1 commands, sized once at construction, so a step never allocates for fixed N.
//!
//! The delayed controller still sees the state at k (the delay is on the efferent path only): with a
//! state-feedback law u_k = -K x_k the applied torque is u_{k-d} = -K x_{k-d}, the loop of
//! control/delayed_loop.hpp. The controller is called every step, in order, exactly once per step (the
//! simulator's run() does so), so that each command enters the FIFO at its own step; reset() before another run.
#include <cstddef>
#include <type_traits>
#include <utility>
#include <vector>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/sim/command.hpp"

namespace finger_lq {

template <int N, class Policy>
class DelayedPolicy {
 public:
  //! `delay_steps` >= 0 control periods (0: the policy itself); `initial` (n) is applied with controller id
  //! `initial_id` on steps k < delay_steps. Throws InvalidArgument for a negative delay or a non-finite initial.
  DelayedPolicy(Policy policy, int delay_steps, const Vec<N>& initial, int initial_id = -1)
      : policy_(std::move(policy)), delay_(delay_steps) {
    detail::require(delay_steps >= 0, "DelayedPolicy: delay_steps must be >= 0, got " + std::to_string(delay_steps),
                    "delay_steps");
    fifo_.resize(static_cast<std::size_t>(delay_steps) + 1);
    reset(initial, initial_id);
  }

  //! The command applied on [t_k, t_k+1): the policy's command of step k - d (or the initial one).
  template <class VecS>
  Command<N> operator()(const VecS& x, Scalar t, int k) {
    // Slot k mod (d + 1) holds the command of step k - d - 1, already applied: it is replaced by step k's,
    // and step k - d's (slot (k - d) mod (d + 1) = (k + 1) mod (d + 1)) is the one applied now. For k < d that
    // slot has not been written since reset(): it still holds the initial command.
    const std::size_t size = fifo_.size();
    const std::size_t in = static_cast<std::size_t>(k) % size;
    fifo_[in] = detail::as_command<N>(policy_(x, t, k));
    return fifo_[(in + 1) % size];
  }

  //! Refills the FIFO with `initial` for a new run from k = 0 (no allocation).
  void reset(const Vec<N>& initial, int initial_id = -1) {
    detail::require_finite(initial, "DelayedPolicy", "initial");
    for (auto& c : fifo_) c = Command<N>{initial, initial_id};
  }

  int delay_steps() const { return delay_; }

 private:
  Policy policy_;
  int delay_;
  std::vector<Command<N>> fifo_;
};

//! DelayedPolicy with the policy type deduced: make_delayed<3>(policy, 20, tau_start).
template <int N, class Policy>
DelayedPolicy<N, std::decay_t<Policy>> make_delayed(Policy&& policy, int delay_steps, const Vec<N>& initial,
                                                    int initial_id = -1) {
  return {std::forward<Policy>(policy), delay_steps, initial, initial_id};
}

}  // namespace finger_lq
