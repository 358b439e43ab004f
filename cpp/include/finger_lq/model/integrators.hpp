#pragma once
//! One-step integrators for xdot = f(x) with a control held constant over the step.
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! Explicit Euler x + dt f(x): the discretisation of the paper (eq. 8).
template <class VecS, class Fn>
VecS euler_step(Fn&& f, const VecS& x, Scalar dt) {
  return x + dt * f(x);
}

//! Classical fourth-order Runge-Kutta step (local error O(dt^5), global O(dt^4)).
template <class VecS, class Fn>
VecS rk4_step(Fn&& f, const VecS& x, Scalar dt) {
  const VecS k1 = f(x);
  const VecS k2 = f((x + Scalar(0.5) * dt * k1).eval());
  const VecS k3 = f((x + Scalar(0.5) * dt * k2).eval());
  const VecS k4 = f((x + dt * k3).eval());
  return x + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
}

}  // namespace finger_lq
