#pragma once
//! What a policy returns to the simulator, and a policy that switches controllers at a step.
#include <cmath>
#include <type_traits>
#include <utility>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! A policy's output: the joint torque and the id of the controller that produced it (recorded
//! in every sample as `controller`). A policy may also return a plain Vec<N> (controller id 0).
template <int N>
struct Command {
  Vec<N> tau;          //!< joint torques [N m] (n), held over the control period
  int controller = 0;  //!< id of the active controller, e.g. 0 = free-motion iLQR, 1 = constrained LQ
};

namespace detail {
template <class T>
struct is_command : std::false_type {};
template <int N>
struct is_command<Command<N>> : std::true_type {};

//! A policy's return value as a Command<N>: a Command passes through, a plain Vec<N> gets controller id 0.
//! The one conversion the policy wrappers (DelayedPolicy, LaggedPolicy) share.
template <int N, class R>
Command<N> as_command(R&& r) {
  if constexpr (is_command<std::decay_t<R>>::value)
    return std::forward<R>(r);
  else
    return Command<N>{Vec<N>(std::forward<R>(r)), 0};
}
}  // namespace detail

//! The first step k with k dt >= t_switch (t_switch = 0.35 s, dt = 1 ms: k = 350). A t_switch
//! within 1e-9 dt of a grid point counts as that grid point.
inline int switch_step(Scalar t_switch, Scalar dt) {
  detail::require(std::isfinite(t_switch) && t_switch >= 0,
                  "switch_step: t_switch must be finite and >= 0, got " + detail::fmt(t_switch));
  detail::require(std::isfinite(dt) && dt > 0, "switch_step: dt must be finite and > 0, got " + detail::fmt(dt));
  return static_cast<int>(std::ceil(t_switch / dt - 1e-9));
}

//! Runs `first` for control steps k < k_switch and `second` from k_switch on, tagging the
//! torque with `first_id` / `second_id`. Both are called as policy(x, t, k) with the global
//! step k and time t; each may return Vec<N> or Command<N> (its own id is then replaced).
template <int N, class First, class Second>
class SwitchedPolicy {
 public:
  SwitchedPolicy(First first, Second second, int k_switch, int first_id = 0, int second_id = 1)
      : first_(std::move(first)),
        second_(std::move(second)),
        k_switch_(k_switch),
        first_id_(first_id),
        second_id_(second_id) {}

  template <class VecS>
  Command<N> operator()(const VecS& x, Scalar t, int k) {
    Command<N> c;
    if (k < k_switch_) {
      c.tau = tau_of(first_(x, t, k));
      c.controller = first_id_;
    } else {
      c.tau = tau_of(second_(x, t, k));
      c.controller = second_id_;
    }
    return c;
  }

  int k_switch() const { return k_switch_; }

 private:
  template <class R>
  static Vec<N> tau_of(R&& r) {
    if constexpr (detail::is_command<std::decay_t<R>>::value)
      return std::forward<R>(r).tau;
    else
      return Vec<N>(std::forward<R>(r));
  }

  First first_;
  Second second_;
  int k_switch_;
  int first_id_, second_id_;
};

//! SwitchedPolicy with deduced policy types: make_switched<3>(ilqr, lq, switch_step(0.35, dt)).
template <int N, class First, class Second>
SwitchedPolicy<N, std::decay_t<First>, std::decay_t<Second>> make_switched(First&& first, Second&& second, int k_switch,
                                                                           int first_id = 0, int second_id = 1) {
  return {std::forward<First>(first), std::forward<Second>(second), k_switch, first_id, second_id};
}

}  // namespace finger_lq
