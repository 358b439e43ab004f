#pragma once
//! The contact design of Theorem 2 for the finger with a first-order torque lag (issue 18, item 3).
//!
//! The state is z = (theta, thetadot, tau) (3n), the control the command u (n). The constrained DAE (eq. 17 with
//! tau as the chain's torque) plus the lag tau' = (u - tau) / T, linearised at (theta0, 0, tau0 = u0, lambda0),
//! where u0 = C(theta0, 0) + G(theta0) + J_Phi^T lambda0 is the equilibrium torque of linearise_dae (the lag
//! holds tau = u at rest, so the equilibrium command is tau0), and discretised by explicit Euler (eq. 19):
//!   A_z = [[A, B], [0, (1 - dt/T) I]],  B_z = [0; (dt/T) I],  C_z = [C; 0],  D_z = [D, 0],
//! with (A, B, C, D) the chain's eqs. 19-20 at the same point. docs/actuator_lag.md derives it and the relative
//! degrees it has: sigma_i = 2 (the multiplier reaches the constraint's second difference as before) but r_i = 3
//! (the command reaches it only through the lag), so L = D A B = 0 and Ebar = 0 in eq. 22: the multiplier of
//! step k does not depend on the command of step k. realise_dae, reduce_cost, solve_riccati and the steady
//! state are the general ones (Gamma and T built from the sigma_i found); the reduced continuous model and its
//! ZOH (reduce_continuous) hold for the lag as well, because D_z is still a constraint on positions.
//!
//! The cost is eq. 18 in z with the given chain weights: the torque state carries no stage weight
//! (Q_z = blkdiag(Q, 0)) and R weights the command. The terminal terms of LaggedTerminalWeights (none by default)
//! add the actuator at rest to eq. 18's terminal cost: a weight on tau_N - tau0 (Qf_z = blkdiag(Qf, w_tau I)) and
//! one on the force of the last control period, lambda_{N-1} - lambda_ref (P of step N-1 becomes P + w_lambda I).
//! docs/actuator_lag.md, "Rest at t_final", derives them and why the paper's task with T = 40 ms needs them.
#include <cmath>
#include <string>
#include <vector>

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/dae_linearisation.hpp"
#include "finger_lq/control/dae_realisation.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/actuator.hpp"

namespace finger_lq {

//! Terminal terms of the lagged design (docs/actuator_lag.md, "Rest at t_final"). With the lag the command of the
//! last step, u_{N-1}, reaches only tau_N, and the force of the last period, lambda_{N-1} = lambda0 + Dbar zbar_{N-1}
//! (Ebar = 0), is the force the finger holds at t_final; eq. 18 weights neither beyond the stage weights, so a
//! finite-horizon design that must stop the joints at t_N (Qf) buys the stop with the last torque change and lets
//! the force go. Both are zero in none() (eq. 18 as for the chain); at_rest() is what the task uses.
struct LaggedTerminalWeights {
  Scalar torque = 0;  //!< w_tau [1/(N m)^2]: 1/2 w_tau |tau_N - tau0|^2 (Qf's torque block), >= 0
  Scalar force = 0;   //!< w_lambda [1/N^2]: 1/2 w_lambda |lambda_{N-1} - lambda_ref|^2 (added to P at k = N-1), >= 0

  static LaggedTerminalWeights none() { return {}; }
  //! Unit weights, like eq. 54's Qf = I: the paper's task with T = 40 ms gives the same final force and posture to
  //! 1e-5 N and 1e-4 deg for each weight anywhere in [1e-2, 1e4] (docs/actuator_lag.md), so 1 sits two decades
  //! inside that plateau.
  static LaggedTerminalWeights at_rest() { return {1, 1}; }
  //! Throws InvalidArgument naming terminal.torque or terminal.force unless finite and >= 0.
  void validate() const {
    detail::require(std::isfinite(torque) && torque >= 0,
                    "LaggedTerminalWeights: torque must be finite and >= 0, got " + detail::fmt(torque),
                    "terminal.torque");
    detail::require(std::isfinite(force) && force >= 0,
                    "LaggedTerminalWeights: force must be finite and >= 0, got " + detail::fmt(force),
                    "terminal.force");
  }
};

//! The linearised DAE with the lag (docs/actuator_lag.md) and the equilibrium it was taken at.
template <int N, int M>
struct LaggedDaeLinearisation {
  static constexpr int Z = lagged_state_dim(N);
  DaeLinearisation<N, M> base;  //!< the chain's own eqs. 19-20 at (theta0, 0, lambda0) with torque u0 = tau0
  ActuatorParams actuator;      //!< the lag used (T > 0)
  Scalar dt = 0;                //!< time step [s]
  Vec<Z> x0;                    //!< equilibrium z0 = (theta0, 0, tau0) [rad, rad/s, N m] (3n)
  Vec<N> u0;                    //!< equilibrium command = tau0 [N m] (n)
  Vec<M> lambda0;               //!< equilibrium multipliers [N] (m)
  Mat<Z, Z> F_x;                //!< dFz/dz = [[F_x, F_u], [0, -I/T]] (3n x 3n)
  Mat<Z, N> F_u;                //!< dFz/du = [0; I/T] (3n x n)
  Mat<Z, M> F_lambda;           //!< dFz/dlambda = [F_lambda; 0] (3n x m)
  Mat<Z, Z> A;                  //!< I + dt dFz/dz (3n x 3n)
  Mat<Z, N> B;                  //!< dt dFz/du (3n x n)
  Mat<Z, M> C;                  //!< dt dFz/dlambda (3n x m)
  Mat<M, Z> D;                  //!< [D, 0] = dt [J_Phi, 0, 0] (m x 3n)
};

//! Linearises the DAE with the lag at (theta0 [rad] (n), thetadot = 0, tau0, lambda0 [N] (m)).
//! Throws InvalidArgument for T = 0 (the paper's model: use linearise_dae), a delay, dt >= 2T (explicit Euler
//! of the lag diverges), bad sizes or settings; NumericalError as linearise_dae.
template <int N, int M>
LaggedDaeLinearisation<N, M> linearise_lagged_dae(const Chain<N>& chain, const Constraint<M>& constraint,
                                                  const no_deduce<Vec<N>>& theta0, const no_deduce<Vec<M>>& lambda0,
                                                  const ActuatorParams& actuator,
                                                  const LinearisationSettings& settings = {});

//! The design of Theorem 2 on the lagged model: linearisation, realisation, reduced cost, sweep, steady state.
template <int N, int M>
struct LaggedConstrainedLqDesign {
  ConstrainedLqSettings settings;              //!< the weights used, in z: Q, Qf (3n x 3n), x_star, x_ref (3n)
  ActuatorParams actuator;                     //!< the lag (T > 0)
  LaggedTerminalWeights terminal;              //!< the terminal terms used (Qf's torque block is in settings.Qf)
  MatX P_last;                                 //!< the extra weight on lambda_{N-1}: terminal.force I (m x m)
  LaggedDaeLinearisation<N, M> linearisation;  //!< the augmented eqs. 19-20
  DaeRealisation realisation;                  //!< eqs. 21-22 (sigma_i = 2, r_i = 3, Ebar = 0)
  ReducedCost cost;                            //!< eq. 23
  RiccatiSequence riccati;                     //!< eqs. 25-31
  SteadyStateLq steady_state;                  //!< reduced DARE (after the horizon)
  ReducedContinuousModel continuous;           //!< the reduced dynamics in continuous time and its exact ZOH
  LoopCheck loop;                              //!< the designed loop's spectral radius

  int horizon() const { return static_cast<int>(riccati.K.size()); }
  int reduced_dim() const { return realisation.reduced_dim; }

  //! zbar = V2^T (z - z0) (nr) for a full state z (3n).
  VecX reduced_state(const VecX& z) const {
    detail::require_size(z.size(), linearisation.x0.size(), "LaggedConstrainedLqDesign::reduced_state", "z");
    return realisation.V2.transpose() * (z - VecX(linearisation.x0));
  }
  //! The command u_k = u0 + delta u_k of eq. 24 at full state z (3n), k in [0, N-1] (design-time, allocates).
  VecX control(const VecX& z, int k) const {
    detail::require(k >= 0 && k < horizon(), "LaggedConstrainedLqDesign::control: k must lie in [0, " +
                                                 std::to_string(horizon() - 1) + "], got " + std::to_string(k));
    const size_t i = static_cast<size_t>(k);
    return VecX(linearisation.u0) - riccati.Kx[i] * reduced_state(z) - riccati.feedforward[i];
  }
  //! The multiplier predicted by eq. 22: lambda0 + Dbar V2^T (z - z0) + Ebar (u - u0) (m); Ebar = 0 here.
  VecX predicted_lambda(const VecX& z, const VecX& u) const {
    detail::require_size(u.size(), linearisation.u0.size(), "LaggedConstrainedLqDesign::predicted_lambda", "u");
    return VecX(linearisation.lambda0) + realisation.Dbar * reduced_state(z) +
           realisation.Ebar * (u - VecX(linearisation.u0));
  }
  //! The optimal cost from full state z (3n) at k = 0: 1/2 zbar^T S_0 zbar + v_0^T zbar + c_0.
  Scalar predicted_cost(const VecX& z) const {
    const VecX zb = reduced_state(z);
    return 0.5 * zb.dot(riccati.S[0] * zb) + riccati.v[0].dot(zb) + riccati.c[0];
  }
  //! The feedback gain on the full state, Kx_k V2^T (n x 3n): basis-independent.
  MatX full_state_gain(int k) const {
    detail::require(k >= 0 && k < horizon(), "LaggedConstrainedLqDesign::full_state_gain: k out of range");
    return riccati.Kx[static_cast<size_t>(k)] * realisation.V2.transpose();
  }
};

//! The real-time form of eq. 24 for the lagged design, as ConstrainedLqController for the chain: the command
//! u = u0 - Kx_k V2^T (z - z0) - feedforward_k for the full state z = (theta, thetadot, tau) (3n), the gains folded
//! onto z at construction; after the horizon the steady-state law if the DARE converged to a stabilising
//! solution, else the last step's; k < 0 is treated as 0. compute() and predicted_lambda() are noexcept and make
//! no heap allocation for compile-time N and M. The torque state tau is the actuator's (measured or estimated).
template <int N, int M>
class LaggedConstrainedLqController {
 public:
  static constexpr int Z = lagged_state_dim(N);
  using StateGain = Mat<N, Z>;

  explicit LaggedConstrainedLqController(const LaggedConstrainedLqDesign<N, M>& d);

  int horizon() const noexcept { return static_cast<int>(gains_.size()); }
  bool uses_steady_state() const noexcept { return uses_steady_state_; }

  //! The command u = u0 + delta u (eq. 24) at full state z (3n), step k [N m] (n).
  Vec<N> compute(const Vec<Z>& z, int k) const noexcept;
  //! The multiplier predicted by eq. 22 for (z (3n), u (n)) [N] (m); Ebar = 0, so u does not enter.
  Vec<M> predicted_lambda(const Vec<Z>& z, const Vec<N>& u) const noexcept;

  //! Full-state gain of step k (Kx_k V2^T, n x 3n); k >= N gives the law used after the horizon.
  const StateGain& gain(int k) const noexcept {
    return k < horizon() ? gains_[static_cast<size_t>(k < 0 ? 0 : k)] : steady_gain_;
  }
  //! Feed-forward of step k [N m] (n).
  const Vec<N>& feedforward(int k) const noexcept {
    return k < horizon() ? feedforward_[static_cast<size_t>(k < 0 ? 0 : k)] : steady_feedforward_;
  }
  const Vec<Z>& x0() const noexcept { return z0_; }
  const Vec<N>& u0() const noexcept { return u0_; }
  const Vec<M>& lambda0() const noexcept { return lambda0_; }

 private:
  Vec<Z> z0_;                        // equilibrium (theta0, 0, tau0) (3n)
  Vec<N> u0_;                        // equilibrium command = tau0 [N m] (n)
  Vec<M> lambda0_;                   // equilibrium multiplier [N] (m)
  std::vector<StateGain> gains_;     // Kx_k V2^T (n x 3n), k = 0..N-1
  std::vector<Vec<N>> feedforward_;  // (n), k = 0..N-1
  StateGain steady_gain_;            // law after the horizon (n x 3n)
  Vec<N> steady_feedforward_;        // (n)
  bool uses_steady_state_ = false;
  Mat<M, Z> lambda_z_;  // Dbar V2^T (m x 3n)
  Mat<M, N> lambda_u_;  // Ebar (m x n), zero for the lag
};

//! Designs the regulator of Theorem 2 for the lagged finger at (theta0 [rad] (n), 0, tau0, lambda0 [N] (m)).
//! `settings` are the chain's (Q, Qf 2n x 2n, x_star, x_ref 2n: ConstrainedLqSettings::validate(n, m)); the design
//! pads them to z (header note), with the terminal terms of `terminal`. Throws InvalidArgument naming the field
//! (time_constant, delay_steps, terminal.*, the settings'), NumericalError for a rank-deficient constraint Jacobian
//! or a singular realisation.
template <int N, int M>
LaggedConstrainedLqDesign<N, M> design_lagged_constrained_lq(const Chain<N>& chain, const Constraint<M>& constraint,
                                                             const no_deduce<Vec<N>>& theta0,
                                                             const no_deduce<Vec<M>>& lambda0,
                                                             const ActuatorParams& actuator,
                                                             const ConstrainedLqSettings& settings,
                                                             const LaggedTerminalWeights& terminal = {});

namespace detail {
//! The chain's settings in z = (x, tau): Q padded with a zero torque block, Qf with torque_weight I (0: none),
//! x_star with tau0, x_ref with 0. Compiled once (cpp/src/control/lagged_contact_design.cpp).
ConstrainedLqSettings lagged_settings(const ConstrainedLqSettings& s, const VecX& tau0, Scalar torque_weight = 0);

//! The backward sweep of Theorem 2 with the multiplier of the last step weighted by P + P_last (m x m):
//! lambda_{N-1} = lambda0 + Dbar zbar_{N-1} when Ebar = 0, so the extra term is a state cost of step N-1,
//! 1/2 zbar^T Dbar^T P_last Dbar zbar + zbar^T Dbar^T P_last (lambda0 - lambda_ref) + 1/2 |.|^2_{P_last}: one step
//! of eqs. 25-29 with (Qbar, calQ, xbar0, stage constant) so augmented from S_N, v_N, then the N - 1 steps before it
//! from that step's S, v, c as their terminal value (docs/actuator_lag.md, "Rest at t_final"). Compiled once
//! (cpp/src/control/lagged_contact_design.cpp).
RiccatiSequence solve_riccati_last_force(const MatX& Abar, const MatX& Bbar, const ReducedCost& c, const MatX& Dbar,
                                         const MatX& P_last, const VecX& dlambda, int N);
}  // namespace detail

// Definitions, out of line so that the extern template declarations below keep other units from compiling them.

template <int N, int M>
LaggedDaeLinearisation<N, M> linearise_lagged_dae(const Chain<N>& chain, const Constraint<M>& constraint,
                                                  const no_deduce<Vec<N>>& theta0, const no_deduce<Vec<M>>& lambda0,
                                                  const ActuatorParams& actuator,
                                                  const LinearisationSettings& settings) {
  const char* w = "linearise_lagged_dae";
  detail::require_lag(actuator, w);
  settings.validate();
  const Scalar T = actuator.time_constant, dt = settings.dt;
  detail::require(dt < 2 * T,
                  std::string(w) + ": time_constant must be > dt / 2 = " + detail::fmt(dt / 2) +
                      " (explicit Euler of the lag diverges at dt >= 2T), got " + detail::fmt(T),
                  "time_constant");
  LaggedDaeLinearisation<N, M> lin;
  lin.base = linearise_dae(chain, constraint, theta0, lambda0, settings);
  lin.actuator = actuator;
  lin.dt = dt;
  const int n = chain.dof(), m = constraint.count();
  const auto& b = lin.base;
  lin.x0.setZero(3 * n);
  lin.x0.head(2 * n) = b.x0;
  lin.x0.tail(n) = b.u0;  // tau0: at rest the lag holds tau = u = u0
  lin.u0 = b.u0;
  lin.lambda0 = b.lambda0;
  // Continuous: z' = (F(x, tau, lambda), (u - tau) / T), so dFz/dz = [[F_x, F_tau], [0, -I/T]] with F_tau = F_u.
  lin.F_x.setZero(3 * n, 3 * n);
  lin.F_x.topLeftCorner(2 * n, 2 * n) = b.F_x;
  lin.F_x.topRightCorner(2 * n, n) = b.F_u;
  lin.F_x.bottomRightCorner(n, n).diagonal().setConstant(-1 / T);
  lin.F_u.setZero(3 * n, n);
  lin.F_u.bottomRows(n).diagonal().setConstant(1 / T);
  lin.F_lambda.setZero(3 * n, m);
  lin.F_lambda.topRows(2 * n) = b.F_lambda;
  // Explicit Euler (eq. 19). The chain's blocks are copied from linearise_dae's, so that the T-independent part
  // is bit-identical to the paper's design.
  lin.A.setZero(3 * n, 3 * n);
  lin.A.topLeftCorner(2 * n, 2 * n) = b.A;
  lin.A.topRightCorner(2 * n, n) = b.B;
  lin.A.bottomRightCorner(n, n).diagonal().setConstant(1 - dt / T);
  lin.B.setZero(3 * n, n);
  lin.B.bottomRows(n).diagonal().setConstant(dt / T);
  lin.C.setZero(3 * n, m);
  lin.C.topRows(2 * n) = b.C;
  lin.D.setZero(m, 3 * n);
  lin.D.leftCols(2 * n) = b.D;
  return lin;
}

template <int N, int M>
LaggedConstrainedLqDesign<N, M> design_lagged_constrained_lq(const Chain<N>& chain, const Constraint<M>& constraint,
                                                             const no_deduce<Vec<N>>& theta0,
                                                             const no_deduce<Vec<M>>& lambda0,
                                                             const ActuatorParams& actuator,
                                                             const ConstrainedLqSettings& settings,
                                                             const LaggedTerminalWeights& terminal) {
  detail::require_lag(actuator, "design_lagged_constrained_lq");
  settings.validate(chain.dof(), constraint.count());
  terminal.validate();
  LaggedConstrainedLqDesign<N, M> d;
  d.actuator = actuator;
  d.terminal = terminal;
  d.linearisation = linearise_lagged_dae(chain, constraint, theta0, lambda0, actuator, settings.linearisation);
  const auto& lin = d.linearisation;
  d.settings = detail::lagged_settings(settings, VecX(lin.u0), terminal.torque);
  const Eigen::Index m = constraint.count();
  d.P_last = terminal.force * MatX::Identity(m, m);
  d.realisation = realise_dae(lin.A, lin.B, lin.C, lin.D, settings.realisation);
  d.continuous = reduce_continuous(d.realisation, lin.F_x, lin.F_u, lin.dt);
  if (settings.discretisation == Discretisation::ZeroOrderHold) {  // eq. 21 with the exact reduced model
    d.realisation.Abar = d.continuous.exact.A;
    d.realisation.Bbar = d.continuous.exact.B;
  }
  d.cost = reduce_cost(d.realisation, lin.x0, lin.lambda0, lin.u0, d.settings);
  if (terminal.force > 0) {
    const VecX dl = d.settings.lambda_ref.size() ? VecX(VecX(lin.lambda0) - d.settings.lambda_ref) : VecX(lin.lambda0);
    d.riccati = detail::solve_riccati_last_force(d.realisation.Abar, d.realisation.Bbar, d.cost, d.realisation.Dbar,
                                                 d.P_last, dl, settings.horizon);
  } else {
    d.riccati = solve_riccati(d.realisation.Abar, d.realisation.Bbar, d.cost, settings.horizon);
  }
  if (settings.steady_state)  // the DARE of the stage cost alone: the law after the horizon is unchanged
    d.steady_state = solve_steady_state(d.realisation.Abar, d.realisation.Bbar, d.cost, settings.dare_max_iterations,
                                        settings.dare_tolerance);
  d.loop = check_loop(d.riccati.Kx.front(), d.realisation.Abar, d.realisation.Bbar, d.continuous.exact);
  return d;
}

template <int N, int M>
LaggedConstrainedLqController<N, M>::LaggedConstrainedLqController(const LaggedConstrainedLqDesign<N, M>& d)
    : z0_(d.linearisation.x0), u0_(d.linearisation.u0), lambda0_(d.linearisation.lambda0) {
  const MatX V2t = d.realisation.V2.transpose();
  gains_.reserve(static_cast<size_t>(d.horizon()));
  feedforward_.reserve(static_cast<size_t>(d.horizon()));
  for (int k = 0; k < d.horizon(); ++k) {
    gains_.push_back(StateGain(d.riccati.Kx[static_cast<size_t>(k)] * V2t));
    feedforward_.push_back(Vec<N>(d.riccati.feedforward[static_cast<size_t>(k)]));
  }
  uses_steady_state_ = d.steady_state.status == SteadyStateStatus::Converged;
  if (uses_steady_state_) {
    steady_gain_ = d.steady_state.Kx * V2t;
    steady_feedforward_ = d.steady_state.feedforward;
  } else {
    steady_gain_ = gains_.back();
    steady_feedforward_ = feedforward_.back();
  }
  lambda_z_ = d.realisation.Dbar * V2t;
  lambda_u_ = d.realisation.Ebar;
}

template <int N, int M>
auto LaggedConstrainedLqController<N, M>::compute(const Vec<Z>& z, int k) const noexcept -> Vec<N> {
  const StateGain* K = &steady_gain_;
  const Vec<N>* f = &steady_feedforward_;
  if (k < horizon()) {
    const size_t i = static_cast<size_t>(k < 0 ? 0 : k);
    K = &gains_[i];
    f = &feedforward_[i];
  }
  Vec<N> u = u0_ - *f;
  u.noalias() -= *K * (z - z0_);
  return u;
}

template <int N, int M>
auto LaggedConstrainedLqController<N, M>::predicted_lambda(const Vec<Z>& z, const Vec<N>& u) const noexcept -> Vec<M> {
  Vec<M> l = lambda0_;
  l.noalias() += lambda_z_ * (z - z0_);
  l.noalias() += lambda_u_ * (u - u0_);
  return l;
}

// Explicit instantiations for (n, m) = (3, 1), (Dynamic, Dynamic) and (Dynamic, 1) (the task): declared extern here, defined once in the
// library (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(EXTERN, N, M)                                    \
  EXTERN template LaggedDaeLinearisation<N, M> linearise_lagged_dae<N, M>(                       \
      const Chain<N>&, const Constraint<M>&, const no_deduce<Vec<N>>&, const no_deduce<Vec<M>>&, \
      const ActuatorParams&, const LinearisationSettings&);                                      \
  EXTERN template LaggedConstrainedLqDesign<N, M> design_lagged_constrained_lq<N, M>(            \
      const Chain<N>&, const Constraint<M>&, const no_deduce<Vec<N>>&, const no_deduce<Vec<M>>&, \
      const ActuatorParams&, const ConstrainedLqSettings&, const LaggedTerminalWeights&);        \
  EXTERN template class LaggedConstrainedLqController<N, M>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(extern, 3, 1)
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(extern, Dynamic, Dynamic)
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(extern, Dynamic, 1)
#endif

}  // namespace finger_lq
