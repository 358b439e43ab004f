#pragma once
//! Finite-difference twins of the analytic Jacobians (central differences), so that every
//! analytic derivative can be checked against an independent computation, in the tests and
//! by users extending the model. Truncation error O(eps^2), round-off O(u/eps): the default
//! eps = cbrt(machine epsilon) ~ 6e-6 balances them (relative error ~ 1e-10).
#include <cmath>
#include <limits>

#include "finger_lq/fwd.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq {

inline Scalar default_numdiff_step() { return std::cbrt(std::numeric_limits<Scalar>::epsilon()); }

//! Central-difference Jacobian of f at x: column j = (f(x + h e_j) - f(x - h e_j)) / (2 h),
//! with h = eps * max(1, |x_j|). `f` maps a vector like x to a vector of size `rows`.
template <class Fn, class VecIn>
MatX central_difference(Fn&& f, const VecIn& x, Eigen::Index rows, Scalar eps = default_numdiff_step()) {
  MatX Jac(rows, x.size());
  VecIn xp = x, xm = x;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const Scalar h = eps * std::max<Scalar>(1, std::abs(x[j]));
    xp[j] = x[j] + h;
    xm[j] = x[j] - h;
    Jac.col(j) = (f(xp) - f(xm)) / (2 * h);
    xp[j] = xm[j] = x[j];
  }
  return Jac;
}

//! Numerical twin of free_dynamics' F_x and F_u.
template <int N>
void free_dynamics_numdiff(const Chain<N>& chain, const Vec<state_dim(N)>& x, const Vec<N>& u, MatX* F_x, MatX* F_u,
                           Scalar eps = default_numdiff_step()) {
  const Eigen::Index nx = x.size();
  if (F_x)
    *F_x = central_difference([&](const Vec<state_dim(N)>& xx) { return free_dynamics(chain, xx, u); }, x, nx, eps);
  if (F_u) *F_u = central_difference([&](const Vec<N>& uu) { return free_dynamics(chain, x, uu); }, u, nx, eps);
}

//! Numerical twin of constrained_dynamics' F_x, F_u and F_lambda.
template <int N, int M>
void constrained_dynamics_numdiff(const Chain<N>& chain, const Constraint<M>& constraint, const Vec<state_dim(N)>& x,
                                  const Vec<N>& u, const Vec<M>& lambda, MatX* F_x, MatX* F_u, MatX* F_lambda,
                                  Scalar eps = default_numdiff_step()) {
  const Eigen::Index nx = x.size();
  using VS = Vec<state_dim(N)>;
  if (F_x)
    *F_x = central_difference([&](const VS& xx) { return constrained_dynamics(chain, constraint, xx, u, lambda); }, x,
                              nx, eps);
  if (F_u)
    *F_u = central_difference([&](const Vec<N>& uu) { return constrained_dynamics(chain, constraint, x, uu, lambda); },
                              u, nx, eps);
  if (F_lambda)
    *F_lambda = central_difference([&](const Vec<M>& ll) { return constrained_dynamics(chain, constraint, x, u, ll); },
                                   lambda, nx, eps);
}

}  // namespace finger_lq
