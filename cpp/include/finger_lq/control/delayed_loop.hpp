#pragma once
//! What a transport delay on the command does to a designed state-feedback loop (issue 18, item 4).
//!
//! The designs (Theorems 1-2) assume the torque computed at step k acts on [t_k, t_k+1). With a delay of d
//! control periods (the neural path, sim/delayed_policy.hpp) the torque acting then is the one computed
//! d steps earlier, so the designed law u_k = -Kx xbar_k closes the loop
//!   xbar_{k+1} = A xbar_k + B u_{k-d},   u_k = -Kx xbar_k.
//! Its state is z_k = (xbar_k, u_{k-1}, ..., u_{k-d}) (nr + d n) and z_{k+1} = Z z_k with
//!   Z = [ A    0 ... 0  B ]     (xbar_{k+1}: the oldest command acts)
//!       [ -Kx  0 ... 0  0 ]     (u_k, computed now)
//!       [ 0    I       0  ]     (u_{k-1} ... u_{k-d+1}: shifted down one slot)
//!       [ 0       I    0  ]
//! (for d = 0, Z = A - B Kx). The loop is stable iff rho(Z) < 1; its characteristic polynomial for a scalar
//! system is z^(d+1) - a z^d + b k, which the tests check. The designs here do not account for the delay:
//! this measures how much of it the designed loop tolerates.
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! Z above for the loop (A (nr x nr), B (nr x n), Kx (n x nr)) with `delay_steps` >= 0 periods of delay.
//! Throws InvalidArgument (naming the argument) for mismatched sizes or a negative delay.
MatX delayed_loop_matrix(const MatX& A, const MatX& B, const MatX& Kx, int delay_steps);

//! rho(Z): < 1 iff the delayed loop is stable.
Scalar delayed_loop_spectral_radius(const MatX& A, const MatX& B, const MatX& Kx, int delay_steps);

//! The largest delay d in [0, max_delay_steps] such that the loop is stable for every delay 0..d, or -1 if
//! it is unstable without delay (the loop's delay margin in control periods, by scanning).
int delay_margin_steps(const MatX& A, const MatX& B, const MatX& Kx, int max_delay_steps);

}  // namespace finger_lq
