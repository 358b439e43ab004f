#pragma once
//! The free phase's surface clearance as an inequality constraint, by an augmented Lagrangian.
//!
//! Not in the paper (surface_clearance.hpp says why the free phase needs a clearance at all). The
//! penalty of surface_clearance.hpp, w/2 max(0, c_k)^2 with c_k = Phi(H(theta_k)) + margin_k, keeps
//! the plan only as clear as its weight allows (a violation ~ multiplier / w) and is stiff: its
//! Gauss-Newton model knows only the nodes active at the nominal, so near the active set the full
//! step pushes fresh nodes through and the line search backtracks (the paper task's trace).
//! Here the clearance is the constraint
//!
//!   c_k(x_k) = Phi(H(theta_k)) + margin_k <= 0,   k = 0..N-1,   margin_k as surface_clearance.hpp,
//!
//! handled as ALTRO does (Howell, Jackson, Manchester, IROS 2019; Powell-Hestenes-Rockafellar for
//! inequalities, Nocedal & Wright 17.4): the inner iLQR (unchanged) minimises the cost plus, per
//! second (the solver multiplies by dt),
//!
//!   psi_k(x) = ( max(0, lambda_k + rho c_k)^2 - lambda_k^2 ) / (2 rho),
//!
//! whose gradient is max(0, lambda_k + rho c_k) grad c_k and whose Gauss-Newton Hessian is
//! rho grad c_k grad c_k^T on the nodes with lambda_k + rho c_k > 0. After each inner solve the
//! outer loop (solve_with_clearance below) updates lambda_k <- max(0, lambda_k + rho c_k(x_k)) and, if
//! the worst violation did not shrink by `shrink`, rho <- rho * penalty_factor. With the multipliers
//! carrying the constraint force, rho stays moderate: the inner problems are soft, their steps full.
//! The inner solves start loose (cost_tolerance `loose_cost_tolerance`) and end with the solver's
//! own tolerances once the constraint holds to `tolerance` [m]: the result is then a KKT point of
//!
//!   min J (eq. 53)   s.t.   c_k(x_k) <= 0,
//!
//! with multipliers dt lambda_k >= 0 (the discrete ones), stationarity from the last inner solve
//! (its gradient is dJ/du + sum_k dt max(0, lambda_k + rho c_k) dc_k/du) and complementarity
//! lambda_k > 0 only where c_k is within `tolerance` of 0.
//!
//! Only theta = x.head(n) enters, so the same term serves the chain's state (theta, thetadot) and the
//! lagged state (theta, thetadot, tau): NX is the state size. No allocation after construction.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "finger_lq/control/clearance_bound.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/running_penalty.hpp"
#include "finger_lq/control/surface_clearance_settings.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"

namespace finger_lq {

//! The outer loop's settings (only `tolerance` is a task key: free_phase.clearance_tolerance). The defaults were
//! chosen on the paper's task, where the constraint binds at one touch point (365 ms) and at the last step
//! (BENCHMARKS.md): 20 inner iterations in 4 solves (13, 2, 2, 3). A grid of rho_0 1e-6..1e3, factors 1e1..1e7,
//! loose tolerances 1e-3..1e-8, shrink 0.1..0.9 and penalty_max 1e3..1e12 gave 19-33; rho_0 = 300 gave 20 for every
//! factor 1e3..3e4 (150: 19-21, 200: 26, 500: 22-24, 1: 24). rho_0 = 300, below the penalty's w = 1e3, lets the
//! first solve pass the margin by ~1 um while it finds the touch point; rho then jumps by 1e3 while the
//! multipliers carry the force. With the 40 ms actuator lag: 22 iterations in 6 solves (rho_0 = 1 had needed 480,
//! a loose solve at rho = 1e6 crawling to the iteration limit).
struct ClearanceLagrangianSettings {
  Scalar tolerance = 1e-8;             //!< m: the plan may violate c_k <= 0 by at most this
  Scalar penalty_init = 300;           //!< rho of the first solve [1/(s m^2)] (the penalty's weight unit)
  Scalar penalty_factor = 1e3;         //!< rho grows by this when the violation did not shrink enough, > 1
  Scalar penalty_max = 1e8;            //!< rho stops growing here [1/(s m^2)]
  Scalar shrink = 0.1;                 //!< the violation must fall below shrink times the last, in (0, 1)
  Scalar loose_cost_tolerance = 1e-5;  //!< the inner solves' cost_tolerance while the constraint is violated
  int max_updates = 20;                //!< multiplier updates at most (inner solves: one more)

  //! InvalidArgument naming the field (free_phase.clearance_*).
  void validate(const char* where = "ClearanceLagrangianSettings") const {
    const std::string w(where);
    detail::require(std::isfinite(tolerance) && tolerance > 0,
                    w + ": free_phase.clearance_tolerance must be > 0 and finite, got " + detail::fmt(tolerance),
                    "free_phase.clearance_tolerance");
    detail::require(std::isfinite(penalty_init) && penalty_init > 0,
                    w + ": penalty_init must be > 0 and finite, got " + detail::fmt(penalty_init));
    detail::require(std::isfinite(penalty_factor) && penalty_factor > 1,
                    w + ": penalty_factor must be > 1 and finite, got " + detail::fmt(penalty_factor));
    detail::require(std::isfinite(penalty_max) && penalty_max >= penalty_init,
                    w + ": penalty_max must be >= penalty_init and finite, got " + detail::fmt(penalty_max));
    detail::require(shrink > 0 && shrink < 1, w + ": shrink must be in (0, 1), got " + detail::fmt(shrink));
    detail::require(std::isfinite(loose_cost_tolerance) && loose_cost_tolerance >= 0,
                    w + ": loose_cost_tolerance must be >= 0 and finite, got " + detail::fmt(loose_cost_tolerance));
    detail::require(max_updates >= 0 && max_updates <= 1000,
                    w + ": max_updates must be in [0, 1000], got " + std::to_string(max_updates));
  }
};

//! How the outer loop ended.
struct ClearanceLagrangianOutcome {
  int updates = 0;               //!< multiplier updates made
  int inner_solves = 0;          //!< iLQR solves (updates + 1 unless one failed)
  int inner_iterations = 0;      //!< accepted iLQR iterations over all solves
  Scalar max_violation = 0;      //!< max_k c_k(x_k) of the returned plan [m]
  Scalar penalty = 0;            //!< rho of the last solve [1/(s m^2)]
  bool satisfied = false;        //!< max_violation <= tolerance and the last solve converged
  IlqrStatus last_status = IlqrStatus::IterationLimit;  //!< the last inner solve's
};

//! The augmented-Lagrangian term psi_k of the clearance (above) for a chain of N links, on a state of size NX
//! whose head is theta. Multipliers sized once (the horizon).
template <int N, int MC, int NX = state_dim(N)>
class ClearanceLagrangian final : public RunningPenalty<NX> {
 public:
  using VecS = Vec<NX>;
  using MatSS = Mat<NX, NX>;

  //! `clearance`: margin and ramp (its weight is not used); `horizon` N steps of `dt`.
  ClearanceLagrangian(const Chain<N>& chain, const Constraint<MC>& surface, const SurfaceClearanceSettings& clearance,
                      const ClearanceLagrangianSettings& settings, Scalar dt, int horizon)
      : chain_(chain),
        surface_(surface),
        clearance_(clearance),
        settings_(settings),
        dt_(dt),
        horizon_(horizon),
        lambda_(static_cast<std::size_t>(std::max(horizon, 1)), Scalar(0)),
        rho_(settings.penalty_init),
        jphi_(Vec<N>::Zero(chain.dof())),
        bound_(chain, surface.jacobian().row(0).norm(), horizon) {
    clearance_.validate("ClearanceLagrangian");
    settings_.validate("ClearanceLagrangian");
    detail::require(dt > 0 && std::isfinite(dt), "ClearanceLagrangian: dt must be > 0, got " + detail::fmt(dt));
    detail::require(horizon >= 1, "ClearanceLagrangian: horizon must be >= 1, got " + std::to_string(horizon));
  }

  const ClearanceLagrangianSettings& settings() const { return settings_; }
  int horizon() const { return horizon_; }

  //! margin_k [m] at step k (surface_clearance.hpp).
  Scalar margin(int k) const {
    const Scalar to_go = (horizon_ - k) * dt_;
    return clearance_.margin * std::min<Scalar>(1, to_go / clearance_.ramp);
  }
  //! c_k(x) = Phi(H(theta)) + margin_k [m]: <= 0 is clear.
  Scalar constraint(const VecS& x, int k) const {
    return surface_.value(chain_.fingertip(x.head(chain_.dof())))[0] + margin(k);
  }
  //! max_k c_k(x_k), k = 0..N-1, over a trajectory of N+1 states [m].
  Scalar max_violation(const std::vector<VecS>& x) const {
    Scalar v = -std::numeric_limits<Scalar>::infinity();
    for (int k = 0; k < horizon_; ++k) v = std::max(v, constraint(x[k], k));
    return v;
  }

  //! lambda_k [1/(s m)]: the discrete multiplier of c_k <= 0 is dt lambda_k.
  const std::vector<Scalar>& multipliers() const { return lambda_; }
  Scalar penalty() const { return rho_; }
  void set_penalty(Scalar rho) { rho_ = rho; }
  //! lambda = 0, rho = penalty_init (a fresh outer loop).
  void reset() {
    std::fill(lambda_.begin(), lambda_.end(), Scalar(0));
    rho_ = settings_.penalty_init;
  }
  //! The first-order multiplier update lambda_k <- max(0, lambda_k + rho c_k(x_k)) at the solved plan.
  void update_multipliers(const std::vector<VecS>& x) {
    for (int k = 0; k < horizon_; ++k) lambda_[k] = shifted(constraint(x[k], k), k);
  }

  //! psi_k per second.
  Scalar value(const VecS& x, int k) const override {
    const Scalar l = lambda_[k];
    const Scalar m = provably_inactive(x, k) ? Scalar(0) : shifted(seen_constraint(x, k), k);
    return (m * m - l * l) / (2 * rho_);
  }

  //! scale * (gradient, Gauss-Newton Hessian) of psi_k.
  void accumulate(const VecS& x, int k, Scalar scale, VecS& g, MatSS& H) const override {
    const int n = chain_.dof();
    const auto theta = x.head(n);
    if (provably_inactive(x, k)) return;
    const Scalar m = shifted(seen_constraint(x, k), k);
    if (m <= 0) return;  // inactive node: psi_k = -lambda_k^2 / (2 rho), flat
    jphi_.noalias() = chain_.jacobian(theta).transpose() * surface_.jacobian().row(0).transpose();
    g.head(n).noalias() += (scale * m) * jphi_;
    jphi_ *= std::sqrt(scale * rho_);  // H += v v^T, v = sqrt(scale rho) grad c: symmetric to the last bit
    H.topLeftCorner(n, n).noalias() += jphi_ * jphi_.transpose();
  }

 private:
  //! max(0, lambda_k + rho c): the multiplier the term applies at c.
  Scalar shifted(Scalar c, int k) const { return std::max<Scalar>(0, lambda_[k] + rho_ * c); }

  //! c_k(x), remembered for provably_inactive.
  Scalar seen_constraint(const VecS& x, int k) const {
    const Scalar c = constraint(x, k);
    bound_.remember(x, k, c);
    return c;
  }

  //! True when max(0, lambda_k + rho c_k(x)) = 0 follows from clearance_bound.hpp's bound, without the
  //! fingertip: then value and accumulate return what the exact term gives (m = 0) to the bit. The bound's
  //! slack times rho is far above the round-off of lambda + rho c too (rho <= penalty_max).
  bool provably_inactive(const VecS& x, int k) const { return lambda_[k] + rho_ * bound_.upper(x, k) < 0; }

  Chain<N> chain_;
  Constraint<MC> surface_;
  SurfaceClearanceSettings clearance_;
  ClearanceLagrangianSettings settings_;
  Scalar dt_;
  int horizon_;
  std::vector<Scalar> lambda_;  // per step, sized once
  Scalar rho_;
  mutable Vec<N> jphi_;               // scratch: grad_theta c_k
  mutable ClearanceBound<N> bound_;  // the last exact c_k per node (provably_inactive)
};

//! The outer loop (above) around `solver`, whose running penalty must already include `al` (alone or in a sum):
//! solves from x0 (zero controls), then re-solves warm-started after each multiplier update. `on_solve(result,
//! outcome)` is called after every inner solve (e.g. to gather the traces; it may allocate, the loop does not).
//! The solver's own settings are restored on return; its result is the last inner solve's.
template <class Model, class Lagrangian, class OnSolve>
ClearanceLagrangianOutcome solve_with_clearance(IlqrSolver<Model>& solver, Lagrangian& al,
                                                const typename IlqrSolver<Model>::VecS& x0, OnSolve&& on_solve) {
  const ClearanceLagrangianSettings& st = al.settings();
  const IlqrSettings tight = solver.settings();
  IlqrSettings loose = tight;
  loose.cost_tolerance = std::max(tight.cost_tolerance, st.loose_cost_tolerance);
  al.reset();
  ClearanceLagrangianOutcome out;
  bool is_tight = st.loose_cost_tolerance <= tight.cost_tolerance;
  solver.set_settings(is_tight ? tight : loose);
  const auto* res = &solver.solve(x0);
  Scalar last = std::numeric_limits<Scalar>::infinity();
  for (;;) {
    ++out.inner_solves;
    out.inner_iterations += res->iterations;
    out.last_status = res->status;
    out.max_violation = al.max_violation(res->x);
    out.penalty = al.penalty();
    out.satisfied = is_tight && res->converged() && out.max_violation <= st.tolerance;
    on_solve(*res, out);
    const bool failed = res->status == IlqrStatus::NonFinite || (is_tight && !res->converged());
    if (out.satisfied || failed || out.updates >= st.max_updates) break;
    al.update_multipliers(res->x);  // with the rho of this solve (Bertsekas' method of multipliers)
    ++out.updates;
    // A violation that did not shrink enough: stiffen for the next solve.
    if (out.max_violation > st.tolerance && out.max_violation > st.shrink * last)
      al.set_penalty(std::min(st.penalty_max, al.penalty() * st.penalty_factor));
    last = std::max(out.max_violation, st.tolerance);
    // Tight once the constraint holds (the update then changes lambda by rho c_k: little).
    is_tight = is_tight || out.max_violation <= st.tolerance;
    solver.set_settings(is_tight ? tight : loose);
    res = &solver.resolve(x0);
  }
  solver.set_settings(tight);
  return out;
}

}  // namespace finger_lq
