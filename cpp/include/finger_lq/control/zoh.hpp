#pragma once
//! Discretisations of a linear(ised) model xdot = F x + G u over one control period dt.
//!
//! The paper discretises by explicit Euler (after eqs. 8 and 20): A = I + dt F, B = dt G. The exact
//! zero-order-hold (ZOH) discretisation, for u held constant over the period, is
//!   A = e^{F dt},   B = int_0^dt e^{F s} ds G,
//! both read off one exponential of the augmented matrix (Van Loan 1978):
//!   exp([[F, G], [0, 0]] dt) = [[A, B], [0, I]].
//! For slow dynamics (|eig(F)| dt << 1) the two agree to O(dt^2); a light finger's fast contact dynamics
//! at dt = 1 ms is where they part (issue 15). The exponential is Eigen's scaling and squaring with a
//! [13/13] Pade approximant (Higham 2005, unsupported/MatrixFunctions), compiled once (zoh.cpp).
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! How a design turns its continuous linearisation into a discrete model.
enum class Discretisation {
  ExplicitEuler,  //!< A = I + dt F, B = dt G (the paper, eqs. 8 and 20)
  ZeroOrderHold,  //!< A = e^{F dt}, B = int_0^dt e^{F s} ds G (exact for a control held over the period)
};

//! Every discretisation, the task's default (TaskConfig::defaults()) first; their names are to_string's (task
//! files: design.discretisation).
inline constexpr Discretisation kDiscretisations[] = {Discretisation::ZeroOrderHold, Discretisation::ExplicitEuler};

inline const char* to_string(Discretisation d) {
  switch (d) {
    case Discretisation::ExplicitEuler:
      return "euler";
    case Discretisation::ZeroOrderHold:
      return "zoh";
  }
  return "?";
}

//! A discrete linear model x_{k+1} = A x_k + B u_k.
struct DiscreteLinearModel {
  MatX A;  //!< (s x s)
  MatX B;  //!< (s x nu)
};

//! e^X for a square, finite X (scaling and squaring, Pade [13/13]). Throws InvalidArgument otherwise.
MatX matrix_exponential(const MatX& X);

//! The discrete model of xdot = F x + G u over dt (> 0) by the given rule. F (s x s), G (s x nu), finite.
//! Throws InvalidArgument naming the argument for bad sizes, non-finite entries or dt <= 0.
DiscreteLinearModel discretise(const MatX& F, const MatX& G, Scalar dt, Discretisation how);

}  // namespace finger_lq
