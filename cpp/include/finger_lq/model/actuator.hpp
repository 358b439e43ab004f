#pragma once
//! Neuromuscular (actuator) dynamics per joint (issue 18): the joint torque tau follows the command u through a
//! first-order lag, tau' = (u - tau) / T, optionally after a pure delay of d control periods. T = 0 is the paper's
//! model (tau = u, section II): the augmented models (LaggedChainModel, the lagged contact design) need T > 0.
//! docs/actuator_lag.md derives the augmented linearisation and its relative degrees.
#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! State dimension 3n of z = (theta, thetadot, tau) for n joints (Dynamic stays Dynamic).
constexpr int lagged_state_dim(int n) { return n == Dynamic ? Dynamic : 3 * n; }

//! The actuator of every joint (the same for all joints).
struct ActuatorParams {
  Scalar time_constant = 0;  //!< T of tau' = (u - tau) / T [s], >= 0; 0: tau = u (the paper)
  int delay_steps = 0;       //!< pure delay d of the command, in control periods, >= 0 (not yet modelled: must be 0
                             //!< for LaggedChainModel and the lagged contact design)

  //! The paper's direct torque (T = 0, no delay).
  static ActuatorParams direct() { return {}; }
  //! A first-order lag of time constant T [s], no delay.
  static ActuatorParams lag(Scalar T) {
    ActuatorParams a;
    a.time_constant = T;
    return a;
  }

  bool has_lag() const { return time_constant > 0; }

  //! Throws InvalidArgument naming the field.
  void validate() const {
    detail::require(std::isfinite(time_constant) && time_constant >= 0,
                    "ActuatorParams: time_constant must be finite and >= 0 [s], got " + detail::fmt(time_constant),
                    "time_constant");
    detail::require(delay_steps >= 0, "ActuatorParams: delay_steps must be >= 0, got " + std::to_string(delay_steps),
                    "delay_steps");
  }
};

namespace detail {
//! The checks of a model that carries the lag as a state: valid params, T > 0 (T = 0 is the paper's model, which
//! has no torque state: use EulerChainModel / design_constrained_lq), no delay (not modelled yet).
inline void require_lag(const ActuatorParams& a, const char* where) {
  a.validate();
  require(a.time_constant > 0,
          std::string(where) +
              ": time_constant must be > 0 for the lagged model (T = 0 is the paper's direct torque: use the "
              "chain's own model), got " +
              fmt(a.time_constant),
          "time_constant");
  require(a.delay_steps == 0,
          std::string(where) + ": delay_steps must be 0 (a command delay is not modelled here), got " +
              std::to_string(a.delay_steps),
          "delay_steps");
}
}  // namespace detail

}  // namespace finger_lq
