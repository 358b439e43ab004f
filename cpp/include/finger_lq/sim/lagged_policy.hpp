#pragma once
//! The actuator lag in the closed loop (issue 18): per joint the torque tau follows the command u through
//! tau' = (u - tau) / T (model/actuator.hpp). The simulator applies a torque and holds it over the control
//! period; this wrapper is the muscle between the controller and the simulator: it keeps the actuator state tau,
//! shows the controller z = (theta, thetadot, tau) (3n), applies tau_k on [t_k, t_k+1) and then moves tau by the
//! controller's command u_k.
//!
//! A policy wrapper rather than a simulator state: the simulator's events (touchdown, impact, lift-off) act on
//! (theta, thetadot) only, and the torque it holds over a period is what it integrates with for any policy, so
//! the lag lives entirely on the command path, as the delay does (sim/delayed_policy.hpp), and the two compose
//! (controller -> delay -> lag -> joints).
//!
//! The update is the exact sample of the continuous lag driven by a command held over the period (ZOH):
//!   tau_{k+1} = tau_k + (1 - exp(-dt / T)) (u_k - tau_k),
//! not the explicit Euler step of LaggedChainModel (gain dt / T). The wrapper is the plant, so it keeps the
//! continuous lag's own behaviour (stable for every dt / T); the designs' Euler gain is their model, and the
//! difference (dt / T - (1 - exp(-dt / T)) ~ (dt / T)^2 / 2: 3e-4 at T = 40 ms, dt = 1 ms) is a model error the
//! designed loops carry, like the mechanics' Euler step.
//!
//! Allocation-free per step for fixed N (z is a member, sized at construction). The controller is called every
//! step, in order, once per step (the simulator's run() does so); reset() before another run.
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/actuator.hpp"
#include "finger_lq/sim/command.hpp"

namespace finger_lq {

template <int N, class Policy>
class LaggedPolicy {
 public:
  static constexpr int Z = lagged_state_dim(N);

  //! `policy(z (3n), t, k)` returns the command u (n) or a Command<N>; `time_constant` T > 0 [s], `dt` the
  //! control period [s], `tau_start` (n) the torque the actuator holds at k = 0. `commands`, if given, receives
  //! the command u_k of each step k < commands->size() (the caller sizes it: no allocation in a step).
  //! Throws InvalidArgument naming time_constant, dt or tau_start.
  LaggedPolicy(Policy policy, Scalar time_constant, Scalar dt, const Vec<N>& tau_start,
               std::vector<Vec<N>>* commands = nullptr)
      : policy_(std::move(policy)), commands_(commands) {
    detail::require(std::isfinite(time_constant) && time_constant > 0,
                    "LaggedPolicy: time_constant must be finite and > 0 [s], got " + detail::fmt(time_constant),
                    "time_constant");
    detail::require(std::isfinite(dt) && dt > 0, "LaggedPolicy: dt must be finite and > 0 [s], got " + detail::fmt(dt),
                    "dt");
    gain_ = -std::expm1(-dt / time_constant);  // 1 - exp(-dt / T), accurate for dt << T
    z_.setZero(3 * tau_start.size());
    reset(tau_start);
  }

  //! The torque applied on [t_k, t_k+1): the actuator's tau_k; then tau_{k+1} from the controller's u_k.
  template <class VecS>
  Command<N> operator()(const VecS& x, Scalar t, int k) {
    const Eigen::Index n = tau_.size();
    z_.head(2 * n) = x;
    z_.tail(n) = tau_;
    Command<N> c = detail::as_command<N>(policy_(static_cast<const Vec<Z>&>(z_), t, k));
    if (commands_ && k >= 0 && static_cast<std::size_t>(k) < commands_->size())
      (*commands_)[static_cast<std::size_t>(k)] = c.tau;
    std::swap(c.tau, tau_);  // c.tau = tau_k (applied now), tau_ = u_k
    tau_ = c.tau + gain_ * (tau_ - c.tau);
    return c;
  }

  //! The actuator state for a new run from k = 0 (no allocation).
  void reset(const Vec<N>& tau_start) {
    detail::require_finite(tau_start, "LaggedPolicy", "tau_start");
    tau_ = tau_start;
  }

  //! The torque the actuator will apply at the next step.
  const Vec<N>& torque() const { return tau_; }
  //! 1 - exp(-dt / T): the fraction of the gap u - tau closed in one period.
  Scalar gain() const { return gain_; }

 private:
  Policy policy_;
  std::vector<Vec<N>>* commands_;
  Scalar gain_ = 0;
  Vec<N> tau_;
  Vec<Z> z_;
};

//! LaggedPolicy with the policy type deduced: make_lagged<3>(policy, 0.04, 1e-3, tau_start).
template <int N, class Policy>
LaggedPolicy<N, std::decay_t<Policy>> make_lagged(Policy&& policy, Scalar time_constant, Scalar dt,
                                                  const Vec<N>& tau_start, std::vector<Vec<N>>* commands = nullptr) {
  return {std::forward<Policy>(policy), time_constant, dt, tau_start, commands};
}

}  // namespace finger_lq
