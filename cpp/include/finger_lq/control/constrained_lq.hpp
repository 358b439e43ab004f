#pragma once
//! The contact-constrained LQ regulator (section III.B, Theorem 2, eqs. 18 and 23-31).
//!
//! Cost, in the full coordinates (eq. 18 discretised, with references: the paper's cost is x_ref = 0,
//! lambda_ref = 0, u_ref = 0):
//!   V = 1/2 (x_N - x*)^T Qf (x_N - x*)
//!     + 1/2 sum_{k=0}^{N-1} (x_k - x_ref)^T Q (x_k - x_ref) + (lambda_k - lambda_ref)^T P (lambda_k - lambda_ref)
//!                          + (u_k - u_ref)^T R (u_k - u_ref).
//! With x_k = x0 + W2 xbar_k, lambda_k = lambda0 + Dbar xbar_k + Ebar delta u_k, u_k = u0 + delta u_k (eqs. 21-22)
//! it becomes eq. 23 with the constant forcing vectors
//!   xbar0 = W2^T Q (x0 - x_ref) + Dbar^T P (lambda0 - lambda_ref),   ubar0 = R (u0 - u_ref) + Ebar^T P (lambda0 - lambda_ref)
//! (the paper's xbar0 = W2^T Q x0 + Dbar^T P lambda0, ubar0 = R u0 + Ebar^T P lambda0 when the references are zero),
//! Qbar = W2^T Q W2 + Dbar^T P Dbar, Pbar = Dbar^T P Ebar, Rbar = R + Ebar^T P Ebar.
//!
//! Terminal term. Substituting x_N = x0 + W2 xbar_N into 1/2 (x_N - x*)^T Qf (x_N - x*) gives
//!   1/2 xbar_N^T (W2^T Qf W2) xbar_N + xbar_N^T W2^T Qf (x0 - x*) + 1/2 (x0 - x*)^T Qf (x0 - x*),
//! i.e. S_N = W2^T Qf W2 and v_N = W2^T Qf (x0 - x*): eq. 31. Eqs. 23 and 34 write it as
//! Qbar_f (xbar_N - V2^T (x* - x0)), whose linear part -W2^T Qf W2 V2^T (x* - x0) equals eq. 31's only when
//! x* - x0 lies on the constraint manifold (W2 V2^T is the projector onto it); they also print
//! Qbar_f = W2^T Q W2 for W2^T Qf W2. This file implements eq. 31, the form derived above (docs/reference_problem.md agrees).
//!
//! Riccati (eqs. 25-30), for k = N-1 .. 0, with calA = Abar - Bbar Rbar^-1 Pbar^T, calQ = Qbar - Pbar Rbar^-1 Pbar^T:
//!   K_k = (Bbar^T S_{k+1} Bbar + Rbar)^-1 Bbar^T S_{k+1} calA,  K_v = (...)^-1 Bbar^T,  K_u = (...)^-1,
//!   S_k = calA^T S_{k+1} (calA - Bbar K_k) + calQ,
//!   v_k = (calA - Bbar K_k)^T v_{k+1} - (K_k + Rbar^-1 Pbar^T)^T ubar0 + xbar0,
//! and the law (eq. 24) delta u_k = -(K_k + Rbar^-1 Pbar^T) xbar_k - K_v v_{k+1} - K_u ubar0, xbar_k = V2^T (x_k - x0).
//! The value function is V_k(xbar) = 1/2 xbar^T S_k xbar + v_k^T xbar + c_k; the scalar c_k (not in the paper)
//! gives the optimal cost.
//!
//! Steady state (beyond the paper): S of the reduced DARE S = calA^T S (calA - Bbar K) + calQ, by the structured
//! doubling algorithm; if the closed loop Abar - Bbar (K + Rbar^-1 Pbar^T) is stable, the fixed point of the v
//! recursion gives the matching constant feed-forward (the limit of the finite-horizon law far from its end).
#include <string>
#include <vector>

#include "finger_lq/control/dae_linearisation.hpp"
#include "finger_lq/control/dae_realisation.hpp"
#include "finger_lq/control/zoh.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

namespace detail {
//! Throws InvalidArgument unless X is square of size n, finite, symmetric and PSD (or PD with `definite`).
void require_weight(const MatX& X, Eigen::Index n, bool definite, const char* where, const char* field);

void require_optional_vector(const VecX& v, Eigen::Index n, const char* where, const char* field);
}  // namespace detail

//! Design settings of the constrained LQ regulator.
struct ConstrainedLqSettings {
  LinearisationSettings linearisation;  //!< dt [s] and the equilibrium projection (eqs. 19-20)
  RealisationSettings realisation;      //!< rank and zero tolerances (eqs. 21-22, Definitions 1-2)
  int horizon = 100;                    //!< N steps (the paper designs on 500-600 ms: 100 steps of 1 ms), >= 1
  MatX Q;                               //!< stage state weight (2n x 2n), PSD
  MatX Qf;                              //!< terminal state weight (2n x 2n), PSD
  MatX P;                               //!< stage multiplier weight (m x m), PSD [1/N^2 per step]
  MatX R;                               //!< stage control weight (n x n), positive definite
  VecX x_star;                          //!< terminal target x* (2n); empty: x0
  VecX x_ref;                           //!< stage state reference (2n); empty: 0 (the paper's eq. 18)
  VecX lambda_ref;                      //!< multiplier reference [N] (m); empty: 0 (the paper's eq. 18)
  VecX u_ref;                           //!< control reference [N m] (n); empty: 0 (the paper's eq. 18)
  //! Weight the torque's deviation from the equilibrium torque u0 instead (u_ref = u0, computed in the design;
  //! u_ref must then be empty). Not the paper: eq. 54 weights tau itself, so its regulator sheds the part of u0
  //! that does not load the contact and lets the posture drift until the terminal weight pulls it back.
  bool u_ref_at_equilibrium = false;
  bool steady_state = true;             //!< also solve the reduced DARE (used after the horizon)
  int dare_max_iterations = 100;        //!< doubling steps for the DARE (each doubles the horizon), >= 1
  Scalar dare_tolerance = 1e-13;        //!< relative change of S at which doubling stops, > 0
  //! The reduced model (Abar, Bbar) of eq. 21: explicit Euler, V2^T (I + dt F_x) W2 and dt V2^T F_u (the paper), or
  //! the exact zero-order hold of the reduced continuous dynamics (ReducedContinuousModel). Dbar and Ebar
  //! (eq. 22) are the same for both.
  Discretisation discretisation = Discretisation::ExplicitEuler;

  //! The paper's weights (eq. 54): Q = 0, Qf = I, P = dt r1 I, R = dt r2 I with r1 = 1e-3, r2 = 1e-4;
  //! no references (lambda_ref = 0). Set lambda_ref = 0.1 to hold the paper's contact force (docs/reference_problem.md).
  static ConstrainedLqSettings paper(int n = 3, int m = 1, Scalar dt = 1e-3, int horizon = 100);

  //! Throws InvalidArgument naming the field (sizes for n joints and m constraints, PSD/PD, finiteness).
  void validate(int n, int m) const;
};

//! The cost in reduced coordinates (eq. 23) and the quantities of eq. 30.
struct ReducedCost {
  VecX ubar0;                 //!< R (u0 - u_ref) + Ebar^T P (lambda0 - lambda_ref) (n)
  VecX xbar0;                 //!< W2^T Q (x0 - x_ref) + Dbar^T P (lambda0 - lambda_ref) (nr)
  MatX Qbar;                  //!< W2^T Q W2 + Dbar^T P Dbar (nr x nr)
  MatX Pbar;                  //!< Dbar^T P Ebar (nr x n)
  MatX Rbar;                  //!< R + Ebar^T P Ebar (n x n)
  MatX Qbar_f;                //!< W2^T Qf W2 = S_N (nr x nr) (eq. 31)
  VecX v_N;                   //!< W2^T Qf (x0 - x*) (nr) (eq. 31)
  MatX calA;                  //!< Abar - Bbar Rbar^-1 Pbar^T (nr x nr) (eq. 30)
  MatX calQ;                  //!< Qbar - Pbar Rbar^-1 Pbar^T (nr x nr) (eq. 30)
  MatX Rbar_inv_PbarT;        //!< Rbar^-1 Pbar^T (n x nr)
  Scalar stage_constant = 0;  //!< 1/2 [(x0-x_ref)^T Q (x0-x_ref) + (lambda0-lambda_ref)^T P (..) + (u0-u_ref)^T R (..)]
  Scalar terminal_constant = 0;  //!< 1/2 (x0 - x*)^T Qf (x0 - x*)
  VecX x_star;                   //!< the terminal target used (2n)
};

//! The backward sweep of Theorem 2 (eqs. 25-29), indexed by k.
struct RiccatiSequence {
  std::vector<MatX> S;            //!< S_k, k = 0..N (nr x nr); S_N = W2^T Qf W2
  std::vector<VecX> v;            //!< v_k, k = 0..N (nr); v_N = W2^T Qf (x0 - x*)
  std::vector<Scalar> c;          //!< value constants c_k, k = 0..N
  std::vector<MatX> K;            //!< K_k (eq. 25), k = 0..N-1 (n x nr), uses S_{k+1}
  std::vector<MatX> Kv;           //!< K_v (eq. 26), k = 0..N-1 (n x nr)
  std::vector<MatX> Ku;           //!< K_u (eq. 27), k = 0..N-1 (n x n)
  std::vector<MatX> Kx;           //!< K_k + Rbar^-1 Pbar^T: the feedback gain on xbar_k (n x nr)
  std::vector<VecX> feedforward;  //!< K_v v_{k+1} + K_u ubar0 (n): delta u_k = -Kx_k xbar_k - feedforward_k
};

//! Outcome of the reduced DARE.
enum class SteadyStateStatus {
  NotComputed,    //!< settings.steady_state was false
  Converged,      //!< doubling converged and the closed loop is stable: gain and feed-forward valid
  NotConverged,   //!< doubling hit dare_max_iterations
  NotStabilising  //!< converged, but the closed loop has a spectral radius >= 1 (e.g. Q = 0 leaves modes free)
};

inline const char* to_string(SteadyStateStatus s) {
  switch (s) {
    case SteadyStateStatus::NotComputed:
      return "not_computed";
    case SteadyStateStatus::Converged:
      return "converged";
    case SteadyStateStatus::NotConverged:
      return "not_converged";
    case SteadyStateStatus::NotStabilising:
      return "not_stabilising";
  }
  return "unknown";
}

//! The steady-state regulator of the reduced system.
struct SteadyStateLq {
  SteadyStateStatus status = SteadyStateStatus::NotComputed;
  int iterations = 0;          //!< doubling steps taken (then up to two Newton-Hewer refinements)
  MatX S;                      //!< DARE solution (nr x nr)
  MatX K;                      //!< (Bbar^T S Bbar + Rbar)^-1 Bbar^T S calA (n x nr)
  MatX Kx;                     //!< K + Rbar^-1 Pbar^T (n x nr)
  VecX v;                      //!< fixed point of the v recursion (nr), valid when Converged
  VecX feedforward;            //!< K_v v + K_u ubar0 (n), valid when Converged
  Scalar spectral_radius = 0;  //!< of Abar - Bbar Kx
};

//! The linearised DAE in continuous time on its constraint manifold, in the realisation's coordinates
//! xbar = V2^T delta x, delta x = W2 xbar:  xbar' = F xbar + G delta u,  F = V2^T F_x W2, G = V2^T F_u.
//!
//! Why this is the continuous model of eqs. 21-22: with sigma_i = 2 (a constraint on positions, D = dt [J_Phi, 0]),
//! T's rows D, D A span D_c = [J_Phi, 0] and D_c F_x, so W2 spans the manifold D_c dx = 0, D_c F_x dx = 0 (position
//! and rate on the surface). The multiplier that keeps D_c F_x dx = 0 in continuous time,
//! dlambda = -(D_c F_x F_lambda)^-1 (D_c F_x^2 dx + D_c F_x F_u du), is eq. 22's Dbar xbar + Ebar du exactly (G, H, L
//! of the realisation carry dt^3 times these products), and with it the manifold is invariant, so the constrained
//! flow in xbar is F xbar + G du (V2^T F_lambda = 0 removes the multiplier's term). Explicit Euler of this flow is
//! the paper's Abar = I + dt F, Bbar = dt G; `exact` is its zero-order hold, e^{F dt} and int_0^dt e^{F s} ds G.
struct ReducedContinuousModel {
  MatX F;                     //!< V2^T F_x W2 (nr x nr) [1/s]
  MatX G;                     //!< V2^T F_u (nr x n)
  DiscreteLinearModel exact;  //!< the zero-order hold of (F, G) over dt
};

//! The designed loop on the linear model (the stability check at design time). The regulator's law is
//! delta u_k = -Kx_k xbar_k - f_k, so a deviation evolves as xbar_{k+1} = (Abar - Bbar Kx_k) xbar_k. The check
//! measures the spectral radius of that closed loop with the gain at the design's first step, Kx_0 (the law far
//! from the horizon's end, where the terminal weight alone is left and the gain fades), on two models: the
//! design's own (Abar, Bbar) and the exact ZOH one (`exact` of ReducedContinuousModel), which is what the finger
//! does between control instants whichever model the design used.
struct LoopCheck {
  Scalar spectral_radius = 0;               //!< rho(A_zoh - B_zoh Kx_0): < 1 stable
  Scalar design_model_spectral_radius = 0;  //!< rho(Abar - Bbar Kx_0) on the design's own model
  bool stable() const { return spectral_radius < 1; }
};

//! The reduced continuous model (F, G) and its ZOH over dt, from the realisation and the continuous Jacobians
//! F_x (2n x 2n), F_u (2n x n). Throws NumericalError unless every sigma_i = 2 (the derivation above needs it).
ReducedContinuousModel reduce_continuous(const DaeRealisation& re, const MatX& F_x, const MatX& F_u, Scalar dt);

//! The loop check for the gain Kx (n x nr) on the design's model (A, B) and the exact one.
LoopCheck check_loop(const MatX& Kx, const MatX& A, const MatX& B, const DiscreteLinearModel& exact);

//! Reduced cost (eq. 23) from the realisation, the equilibrium (x0 (2n), lambda0 (m), u0 (n)) and the settings.
ReducedCost reduce_cost(const DaeRealisation& re, const VecX& x0, const VecX& lambda0, const VecX& u0,
                        const ConstrainedLqSettings& s);

//! The backward sweep of Theorem 2 (eqs. 25-31) over N steps for the reduced system (Abar, Bbar).
//! `use_eq28_form` evaluates S_k literally as printed (for comparison); the default is the equal, PSD-preserving form.
RiccatiSequence solve_riccati(const MatX& Abar, const MatX& Bbar, const ReducedCost& c, int N,
                              bool use_eq28_form = false);

//! The reduced DARE by the structured doubling algorithm (A_k, G_k, H_k -> S), then the steady gain and,
//! if the closed loop is stable, the fixed point of the v recursion.
SteadyStateLq solve_steady_state(const MatX& Abar, const MatX& Bbar, const ReducedCost& c, int max_iterations,
                                 Scalar tolerance);

//! The whole design of Theorem 2: linearisation, realisation, reduced cost, backward sweep, steady state.
template <int N, int M>
struct ConstrainedLqDesign {
  ConstrainedLqSettings settings;        //!< as given (validated)
  DaeLinearisation<N, M> linearisation;  //!< eqs. 19-20 and the equilibrium used
  DaeRealisation realisation;            //!< eqs. 21-22
  ReducedCost cost;                      //!< eq. 23
  RiccatiSequence riccati;               //!< eqs. 25-31
  SteadyStateLq steady_state;            //!< reduced DARE (after the horizon)
  ReducedContinuousModel continuous;     //!< the reduced dynamics in continuous time and its exact ZOH
  LoopCheck loop;                        //!< the designed loop's spectral radius (design-time stability check)

  int horizon() const { return static_cast<int>(riccati.K.size()); }
  int reduced_dim() const { return realisation.reduced_dim; }

  //! xbar = V2^T (x - x0) (nr) for a full state x (2n).
  VecX reduced_state(const VecX& x) const {
    detail::require_size(x.size(), linearisation.x0.size(), "ConstrainedLqDesign::reduced_state", "x");
    return realisation.V2.transpose() * (x - VecX(linearisation.x0));
  }
  //! u_k = u0 + delta u_k of eq. 24 at full state x (2n), k in [0, N-1] (design-time, allocates).
  VecX control(const VecX& x, int k) const {
    detail::require(k >= 0 && k < horizon(), "ConstrainedLqDesign::control: k must lie in [0, " +
                                                 std::to_string(horizon() - 1) + "], got " + std::to_string(k));
    const size_t i = static_cast<size_t>(k);
    return VecX(linearisation.u0) - riccati.Kx[i] * reduced_state(x) - riccati.feedforward[i];
  }
  //! The multiplier predicted by eq. 22: lambda0 + Dbar V2^T (x - x0) + Ebar (u - u0) (m).
  VecX predicted_lambda(const VecX& x, const VecX& u) const {
    detail::require_size(u.size(), linearisation.u0.size(), "ConstrainedLqDesign::predicted_lambda", "u");
    return VecX(linearisation.lambda0) + realisation.Dbar * reduced_state(x) +
           realisation.Ebar * (u - VecX(linearisation.u0));
  }
  //! The optimal cost from full state x (2n) at k = 0: 1/2 xbar^T S_0 xbar + v_0^T xbar + c_0.
  Scalar predicted_cost(const VecX& x) const {
    const VecX xb = reduced_state(x);
    return 0.5 * xb.dot(riccati.S[0] * xb) + riccati.v[0].dot(xb) + riccati.c[0];
  }
  //! The feedback gain on the full state, Kx_k V2^T (n x 2n): basis-independent.
  MatX full_state_gain(int k) const {
    detail::require(k >= 0 && k < horizon(), "ConstrainedLqDesign::full_state_gain: k out of range");
    return riccati.Kx[static_cast<size_t>(k)] * realisation.V2.transpose();
  }
};

//! Designs the regulator of Theorem 2 at the equilibrium (theta0 [rad] (n), thetadot = 0, lambda0 [N] (m)).
//! Throws InvalidArgument for bad settings or sizes (naming the field), NumericalError for a rank-deficient
//! constraint Jacobian (naming the rank) or a singular realisation.
template <int N, int M>
ConstrainedLqDesign<N, M> design_constrained_lq(const Chain<N>& chain, const Constraint<M>& constraint,
                                                const no_deduce<Vec<N>>& theta0, const no_deduce<Vec<M>>& lambda0,
                                                const ConstrainedLqSettings& settings) {
  settings.validate(chain.dof(), constraint.count());
  ConstrainedLqDesign<N, M> d;
  d.settings = settings;
  d.linearisation = linearise_dae(chain, constraint, theta0, lambda0, settings.linearisation);
  const auto& lin = d.linearisation;
  d.realisation = realise_dae(lin.A, lin.B, lin.C, lin.D, settings.realisation);
  d.continuous = reduce_continuous(d.realisation, lin.F_x, lin.F_u, lin.dt);
  if (settings.discretisation == Discretisation::ZeroOrderHold) {  // eq. 21 with the exact reduced model
    d.realisation.Abar = d.continuous.exact.A;
    d.realisation.Bbar = d.continuous.exact.B;
  }
  if (settings.u_ref_at_equilibrium) {
    ConstrainedLqSettings at_u0 = settings;
    at_u0.u_ref = lin.u0;
    d.cost = reduce_cost(d.realisation, lin.x0, lin.lambda0, lin.u0, at_u0);
  } else {
    d.cost = reduce_cost(d.realisation, lin.x0, lin.lambda0, lin.u0, settings);
  }
  d.riccati = solve_riccati(d.realisation.Abar, d.realisation.Bbar, d.cost, settings.horizon);
  if (settings.steady_state)
    d.steady_state = solve_steady_state(d.realisation.Abar, d.realisation.Bbar, d.cost, settings.dare_max_iterations,
                                        settings.dare_tolerance);
  d.loop = check_loop(d.riccati.Kx.front(), d.realisation.Abar, d.realisation.Bbar, d.continuous.exact);
  return d;
}

//! The real-time form of eq. 24: u = u0 - Kx_k V2^T (x - x0) - feedforward_k, with the per-step gains
//! folded onto the full state (Kx_k V2^T, n x 2n) at construction, which is eq. 24 with xbar = V2^T (x - x0)
//! substituted. A free-flight state (off the surface) is simply projected by V2^T, so the controller can be
//! switched on before contact. After the horizon (k >= N) it applies the steady-state law if the DARE
//! converged to a stabilising solution, otherwise the last gain and feed-forward (k = N-1); k < 0 is
//! treated as 0. For compile-time N and M, compute() and predicted_lambda() make no heap allocation.
template <int N, int M>
class ConstrainedLqController {
 public:
  static constexpr int S = state_dim(N);
  using StateGain = Mat<N, S>;

  explicit ConstrainedLqController(const ConstrainedLqDesign<N, M>& d);

  int horizon() const noexcept { return static_cast<int>(gains_.size()); }
  //! True if k >= N uses the steady-state (DARE) law, false if it repeats the last step's law.
  bool uses_steady_state() const noexcept { return uses_steady_state_; }

  //! u = u0 + delta u (eq. 24) for the full state x (2n) at step k [N m] (n). noexcept, allocation-free for fixed sizes.
  Vec<N> compute(const Vec<S>& x, int k) const noexcept;

  //! The multiplier predicted by eq. 22 for (x (2n), u (n)) [N] (m); allocation-free for fixed sizes.
  Vec<M> predicted_lambda(const Vec<S>& x, const Vec<N>& u) const noexcept;

  //! Full-state feedback gain of step k (Kx_k V2^T, n x 2n); k >= N gives the law used after the horizon.
  const StateGain& gain(int k) const noexcept {
    return k < horizon() ? gains_[static_cast<size_t>(k < 0 ? 0 : k)] : steady_gain_;
  }
  //! Feed-forward K_v v_{k+1} + K_u ubar0 of step k [N m] (n).
  const Vec<N>& feedforward(int k) const noexcept {
    return k < horizon() ? feedforward_[static_cast<size_t>(k < 0 ? 0 : k)] : steady_feedforward_;
  }
  const Vec<S>& x0() const noexcept { return x0_; }
  const Vec<N>& u0() const noexcept { return u0_; }
  const Vec<M>& lambda0() const noexcept { return lambda0_; }

 private:
  Vec<S> x0_;                        // equilibrium state (2n)
  Vec<N> u0_;                        // equilibrium torque [N m] (n)
  Vec<M> lambda0_;                   // equilibrium multiplier [N] (m)
  std::vector<StateGain> gains_;     // Kx_k V2^T (n x 2n), k = 0..N-1
  std::vector<Vec<N>> feedforward_;  // K_v v_{k+1} + K_u ubar0 (n), k = 0..N-1
  StateGain steady_gain_;            // law after the horizon (n x 2n)
  Vec<N> steady_feedforward_;        // (n)
  bool uses_steady_state_ = false;
  Mat<M, S> lambda_x_;  // Dbar V2^T (m x 2n)
  Mat<M, N> lambda_u_;  // Ebar (m x n)
};

// ConstrainedLqController: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int N, int M>
ConstrainedLqController<N, M>::ConstrainedLqController(const ConstrainedLqDesign<N, M>& d)
    : x0_(d.linearisation.x0), u0_(d.linearisation.u0), lambda0_(d.linearisation.lambda0) {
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
  lambda_x_ = d.realisation.Dbar * V2t;
  lambda_u_ = d.realisation.Ebar;
}

template <int N, int M>
auto ConstrainedLqController<N, M>::compute(const Vec<S>& x, int k) const noexcept -> Vec<N> {
  const StateGain* K = &steady_gain_;
  const Vec<N>* f = &steady_feedforward_;
  if (k < horizon()) {
    const size_t i = static_cast<size_t>(k < 0 ? 0 : k);
    K = &gains_[i];
    f = &feedforward_[i];
  }
  Vec<N> u = u0_ - *f;
  u.noalias() -= *K * (x - x0_);
  return u;
}

template <int N, int M>
auto ConstrainedLqController<N, M>::predicted_lambda(const Vec<S>& x, const Vec<N>& u) const noexcept -> Vec<M> {
  Vec<M> l = lambda0_;
  l.noalias() += lambda_x_ * (x - x0_);
  l.noalias() += lambda_u_ * (u - u0_);
  return l;
}

// Explicit instantiations for (n, m) = (3, 1), (Dynamic, 1) and (Dynamic, Dynamic), the last for the
// Python bindings: declared extern here, defined once in the library (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(EXTERN, N, M)                                    \
  EXTERN template ConstrainedLqDesign<N, M> design_constrained_lq<N, M>(                         \
      const Chain<N>&, const Constraint<M>&, const no_deduce<Vec<N>>&, const no_deduce<Vec<M>>&, \
      const ConstrainedLqSettings&);                                                             \
  EXTERN template class ConstrainedLqController<N, M>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(extern, 3, 1)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(extern, 3, 2)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(extern, Dynamic, 1)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(extern, Dynamic, 2)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(extern, Dynamic, Dynamic)
#endif

}  // namespace finger_lq
