#pragma once
//! Free-motion iterative LQR (section III.A, Theorem 1, eqs. 6-16), a robust iLQR and full DDP.
//!
//! Problem: minimise the discrete cost of quadratic_cost.hpp over u_0..u_{N-1} subject to
//! x_{k+1} = f(x_k, u_k) (a model of discrete_model.hpp; for the finger, explicit Euler of eq. 6)
//! and optionally lower <= u_k <= upper.
//!
//! Modes (IlqrMode):
//!  - Paper: Theorem 1 literally. At the nominal (x_k, u_k): A_k, B_k (eq. 8); the backward
//!    recursion S_k, v_k (eqs. 14-16) with the gains K, K_v, K_u (eqs. 11-13); the improvement
//!    du_k = -K dx_k - K_v v_{k+1} - K_u u_k (eq. 10) applied to the LINEARISED system
//!    (dx_{k+1} = A_k dx_k + B_k du_k, dx_0 = 0); then u <- u + du and a new nonlinear open-loop
//!    rollout. No line search, no regularisation: every step is taken, as the paper describes.
//!  - Robust (default): Gauss-Newton iLQR. The same LQ subproblem, but the step is applied in a
//!    nonlinear rollout with feedback on the actual deviation, u = u_k + alpha k_k - K_k (x - x_k),
//!    with a backtracking line search on alpha accepted when the actual reduction is at least
//!    `armijo` times the expected one, and Levenberg-Marquardt regularisation of Q_uu with
//!    Tassa's adaptive schedule (Tassa, Erez, Todorov, IROS 2012). Its end game
//!    (IlqrSettings::end_game, on by default): once Gauss-Newton settles at a linear rate with full
//!    undamped steps, the backward pass adds Ddp's second-order terms while their steps stay full,
//!    for Newton's quadratic convergence at the end (end_game() below).
//!  - Ddp: as Robust, plus the dynamics' second derivatives contracted with the value gradient
//!    V_x at k+1 in Q_xx and Q_ux (full second-order DDP). An iteration whose second-order Q_uu
//!    is not positive definite at the current mu uses the Gauss-Newton pass instead (trace:
//!    `second_order`), so far from the optimum it behaves like Robust and near it like Newton.
//!
//! Sign convention (the paper's): the feedback law is u(x, k) = u_k - K_k (x - x_k); `k_k` is the
//! feedforward step of the last backward pass (zero at an unconstrained optimum).
//!
//! The solver is written as steps (as Crocoddyl's computeDirection / tryStep / stoppingCriteria):
//! run() dispatches once on the mode to run_paper() (Theorem 1, every step taken) or
//! run_regularised() (Robust, Ddp: compute_direction() with the mu schedule, stopping_criteria(),
//! try_step(), accept_step()). The stopping tests are described at stopping_criteria(). The passes
//! over the horizon are in ilqr_backward.hpp (Theorem 1's recursion, the regularised pass, the
//! costate) and ilqr_forward.hpp (the rollouts); their scratch is the IlqrWorkspace
//! (ilqr_workspace.hpp), sized once.
#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/control/euler_blocks.hpp"
#include "finger_lq/control/ilqr_result.hpp"
#include "finger_lq/control/ilqr_settings.hpp"
#include "finger_lq/control/ilqr_workspace.hpp"
#include "finger_lq/control/quadratic_cost.hpp"
#include "finger_lq/control/running_penalty.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

namespace detail {
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace detail

//! iLQR / DDP solver for a discrete model (see discrete_model.hpp). Sizes are fixed at
//! construction; the workspace is allocated once, so a re-solve allocates nothing (for fixed sizes).
template <class Model>
class IlqrSolver {
 public:
  static constexpr int NX = Model::NX;
  static constexpr int NU = Model::NU;
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatSS = Mat<NX, NX>;
  using MatSU = Mat<NX, NU>;
  using MatUS = Mat<NU, NX>;
  using MatUU = Mat<NU, NU>;
  using Cost = QuadraticCost<NX, NU>;
  using Result = IlqrResult<NX, NU>;
  using ControlSequence = std::vector<VecU>;
  //! Whether the backward passes take A and B through explicit Euler's bottom block rows (euler_blocks.hpp).
  static constexpr bool kEulerBlocks = detail::has_explicit_euler_blocks<Model>::value;
  //! The same for a run-time-sized model of three joints (dispatched at run time, as small_product.hpp).
  static constexpr bool kRunTimeEulerBlocks = detail::has_run_time_euler_blocks<Model>::value;

  //! `horizon` N >= 1 steps of `dt` > 0 [s]. InvalidArgument names the field on bad input.
  IlqrSolver(const Model& model, const Cost& cost, Scalar dt, int horizon, const IlqrSettings& settings = {});

  const Model& model() const { return model_; }
  const Cost& cost() const { return cost_; }
  Scalar dt() const { return dt_; }
  int horizon() const { return N_; }
  int nx() const { return nx_; }
  int nu() const { return nu_; }
  const IlqrSettings& settings() const { return settings_; }
  void set_settings(const IlqrSettings& s) {
    s.validate();
    settings_ = s;
    reserve_history();
  }
  //! Replaces the cost (same sizes); validated.
  void set_cost(const Cost& c) {
    c.validate(nx_, nu_, "IlqrSolver");
    cost_ = c;
    q_zero_ = cost_.Q.isZero(0);
  }

  //! An extra running cost (e.g. SurfaceClearance) added to the quadratic one; nullptr removes it.
  //! Not owned: it must outlive every solve that uses it.
  void set_running_penalty(const RunningPenalty<NX>* penalty) { penalty_ = penalty; }
  const RunningPenalty<NX>* running_penalty() const { return penalty_; }

  //! Called at the start of every iteration with its number and the nominal's cost: progress reports,
  //! and a way to stop a long solve (an exception thrown from it leaves solve(); the next solve starts
  //! afresh). Empty (the default) costs one test per iteration; setting it may allocate, calling not.
  using IterationObserver = std::function<void(int iteration, Scalar cost)>;
  void set_iteration_observer(IterationObserver observer) { observer_ = std::move(observer); }

  //! Box bounds lower <= u_k <= upper [N m] (nu each), lower <= upper; infinities allowed.
  void set_control_bounds(const VecU& lower, const VecU& upper);
  void clear_control_bounds() { has_bounds_ = false; }
  bool has_control_bounds() const { return has_bounds_; }
  const VecU& lower_bound() const { return lower_; }
  const VecU& upper_bound() const { return upper_; }

  //! Solves from x0 starting from zero controls (clamped into the bounds).
  const Result& solve(const VecS& x0) {
    check_x0(x0);
    for (auto& u : result_.u) u.setZero();
    return run(x0);
  }

  //! Solves from x0 warm-started from `u_init` (N controls of size nu).
  const Result& solve(const VecS& x0, const ControlSequence& u_init);

  //! Solves from x0 warm-started from the controls of the previous solve.
  const Result& resolve(const VecS& x0) {
    check_x0(x0);
    return run(x0);
  }

  //! Re-plans the tail of the last solution from a measured state (receding horizon, issue 15 item 4): steps
  //! 0..k0-1 stay as they are, x_{k0} = `x_k0`, and u_{k0}..u_{N-1} are optimised towards the same terminal cost at
  //! step N (a shrinking horizon; the running cost and the penalty see the absolute step k, so the clearance ramp
  //! keeps its clock). Warm start: the last solution's feedback law u_k - K_k (x - x_k) rolled out from x_k0, so
  //! the re-plan's cost is never above that law's (robust and ddp accept only decreasing steps). At most
  //! `max_iterations` (<= settings().max_iterations, for which the trace is reserved) iterations, for real-time
  //! use: IterationLimit is then the usual status, and a call of m iterations makes m backward passes, not m + 1:
  //! the gains K_k it returns are those of the last backward pass, with which the last step's feedback rollout ran
  //! (real-time iteration's law; a converged call's gains are at its trajectory, as in solve()). The result's cost,
  //! history and trace are the tail's, sum_{k >= k0} running + terminal (tail_cost). Allocation-free for fixed
  //! sizes, as resolve(). If the warm rollout blows up, the status is NonFinite and the nominal and its gains are
  //! left as they were.
  const Result& resolve_from(int k0, const VecS& x_k0, int max_iterations);

  const Result& result() const { return result_; }

  //! The total discrete cost of a trajectory (N+1 states, N controls).
  Scalar total_cost(const std::vector<VecS>& x, const std::vector<VecU>& u) const {
    Scalar J = cost_.terminal(x[N_]);
    for (int k = 0; k < N_; ++k) J += running(x[k], u[k], k);
    return J;
  }
  //! The cost of its tail from step k0 (0 <= k0 <= N): sum_{k = k0}^{N-1} running(x_k, u_k, k) + terminal(x_N),
  //! what resolve_from(k0, ...) minimises, summed in the order of the solver's rollouts (so that it is their J
  //! bit for bit for the same trajectory).
  Scalar tail_cost(int k0, const std::vector<VecS>& x, const std::vector<VecU>& u) const {
    Scalar J = 0;
    for (int k = k0; k < N_; ++k) J += running(x[k], u[k], k);
    return J + cost_.terminal(x[N_]);
  }

 private:
  using Workspace = IlqrWorkspace<NX, NU>;

  //! What one try_step (the line search of the regularised modes) ended with.
  enum class StepOutcome {
    Accepted,    //!< a step met the Armijo test: its candidate is in the workspace
    AtRoundOff,  //!< the expected reduction fell below J's round-off: the nominal is the optimum
    Rejected,    //!< no step was accepted (raise mu)
  };
  struct StepTrial {
    StepOutcome outcome;
    Scalar cost;  //!< J of the last candidate tried
  };

  // --- The solve, as steps (this file) ---

  //! Checks the mode against the bounds, start()s, then dispatches once on the mode.
  const Result& run(const VecS& x0);

  //! Resets the result for a solve (controls clamped into the bounds, gains zeroed, history cleared,
  //! the per-solve weights dt Q, dt R) and rolls out its nominal from x0; returns J (NaN/Inf if it blew up).
  Scalar start(const VecS& x0);

  //! Theorem 1 literally (eqs. 10-16), from the nominal of cost J: at each iteration A_k, B_k
  //! (eq. 8), the backward recursion (backward_paper, eqs. 11-16), the stopping tests, and the step
  //! du of eq. 10 on the linearised system, always taken (forward_paper). No line search and no
  //! regularisation: a Q_uu that is not positive definite ends the solve (NonFinite), as does a
  //! rollout that blows up.
  const Result& run_paper(const VecS& x0, Scalar J);

  //! Robust and Ddp, from the nominal of cost J: compute_direction() with the mu schedule,
  //! stopping_criteria(), try_step() (the line search), then accept_step() and a smaller mu, or a
  //! larger mu after a rejected search (LineSearchFailed once mu passes reg_max).
  const Result& run_regularised(const VecS& x0, Scalar J);

  //! Iteration `iter` begins at the nominal of cost J: the observer, then A_k, B_k unless the
  //! accepted rollout computed them (timed into info.derivatives_s). False if they are not finite.
  bool begin_iteration(int iter, Scalar J, IlqrIteration& info);

  //! The regularised modes' backward pass, raising mu (Tassa's schedule) until every Q_uu is
  //! positive definite: Ddp tries the second-order pass first at each mu and falls back to
  //! Gauss-Newton (info.second_order says which completed). False once mu passes reg_max; the
  //! gradient then comes from a standalone costate pass, so the trace still reports it.
  bool compute_direction(Scalar& mu, Scalar& dmu, bool second_order, IlqrIteration& info);

  //! Robust mode's end game (IlqrSettings::end_game), after iteration `info` (accepted or not).
  //! Gauss-Newton stalls when two successive iterations take full steps at mu = 0 and the second's
  //! cost reduction is between end_game_contraction and 1 times the first's (`last_change`):
  //! the ratio of successive reductions has settled at a linear rate (above 1, progress is still
  //! speeding up after a line search; below the threshold, Gauss-Newton converges superlinearly and
  //! needs no help). From then on the second-order terms are tried first, and they stay on while
  //! their steps are full Newton steps (alpha = 1, mu = 0); the first iteration whose Newton step
  //! fails at alpha = 1 (then redone with Gauss-Newton: run_regularised), or that needs damping, is
  //! not yet in Newton's region: back to Gauss-Newton, which must stall afresh. The second trigger
  //! (IlqrSettings::end_game_stall): `stalls` counts successive Gauss-Newton steps that backtracked at
  //! mu = 0 with a relative reduction <= end_game_stall; two of them switch the second-order terms on;
  //! any full step or a Newton trial rejected at alpha = 1 resets the count.
  void end_game(const IlqrIteration& info, bool& second_order, Scalar& last_change, int& stalls) const {
    constexpr Scalar none = std::numeric_limits<Scalar>::infinity();  // no full step to compare with
    const bool full_step = info.step == 1 && info.regularization == 0;
    if (!full_step) {
      // A Gauss-Newton step that backtracked at mu = 0 with a small relative reduction: a stall.
      if (!info.second_order && info.step > 0) {
        const bool stalled = info.regularization == 0 && info.cost_change <= settings_.end_game_stall * info.cost;
        stalls = stalled ? stalls + 1 : 0;
      } else if (info.second_order) {
        stalls = 0;  // a Newton trial rejected at alpha = 1
      }
      second_order = settings_.end_game && settings_.end_game_stall > 0 && stalls >= 2;
      last_change = none;
      return;
    }
    stalls = 0;
    const Scalar ratio = info.cost_change / last_change;
    second_order = second_order ||
                   (settings_.end_game && ratio >= settings_.end_game_contraction && ratio <= 1);
    last_change = info.cost_change;
  }

  //! The stopping tests. Every one is relative (the paper's optimum cost is about 1e-9):
  //!  - gradient: max_k |dJ/du_k|_inf <= gradient_tolerance * max_k max(|dt R (u_k - u_ref)|_inf, |B_k^T p_{k+1}|_inf),
  //!    with dJ/du_k = dt R (u_k - u_ref) + B_k^T p_{k+1} from an adjoint pass (p: the costate);
  //!    the two terms cancel at a stationary point, so the bound is relative to their own scale;
  //!  - expected reduction of a full step <= cost_tolerance * J;
  //!  - an accepted full step (alpha = 1) changed J by <= cost_tolerance * J (`small_step`);
  //!  - the expected reduction is below J's own round-off, sqrt(N + 1) eps J (`noise`: a floor under
  //!    the expected-reduction test, and a stop for the line search instead of shrinking alpha on noise).
  //! Paper mode predicts no reduction before its step, so it has only the gradient and step tests
  //! (this overload); the regularised modes all four (the next).
  //! On convergence the last backward pass is at the returned trajectory, so K_k and k_k belong to it.
  bool stopping_criteria(bool small_step) const;
  bool stopping_criteria(bool small_step, Scalar J, Scalar noise) const;

  //! J sums N + 1 terms, each with a few eps of relative round-off: sqrt(N + 1) eps |J|.
  Scalar round_off(Scalar J) const;

  //! The backtracking line search on alpha = 1, f, f^2, ... from the nominal of cost J (rollout_feedback):
  //! Accepted at the first step whose actual reduction is >= 0 and >= armijo times the expected one
  //! (info.step, info.expected_change set); AtRoundOff when a finite rollout's expected reduction is
  //! below `noise` (shorter steps only predict less); else Rejected after max_line_search trials.
  //! At most `trials` rollouts.
  StepTrial try_step(const VecS& x0, Scalar J, Scalar noise, int trials, IlqrIteration& info);

  //! The candidate of cost J_new becomes the nominal (its A_k, B_k with it); J, the history and the
  //! trace are updated. Returns whether it was a small full step (see stopping_criteria).
  bool accept_step(Scalar& J, Scalar J_new, IlqrIteration& info);

  const Result& finish(IlqrStatus s);

  // --- Cost and penalty at a node (this file) ---

  //! Running cost of step k: eq. 9's quadratic term plus dt times the penalty, if any.
  Scalar running(const VecS& x, const VecU& u, int k) const;
  //! ws_.pg = dt * penalty gradient, ws_.pH = dt * its Hessian at (x, k); false (and untouched) without one.
  bool penalty_derivatives(const VecS& x, int k);

  // --- Backward passes (ilqr_backward.hpp) ---

  //! The costate pass p_N = Qf (x_N - x*), p_k = dt Q (x_k - x_ref) + A_k^T p_{k+1}, giving
  //! dJ/du_k = dt R (u_k - u_ref) + B_k^T p_{k+1}. Sets ws_.gradient_norm and ws_.relative_gradient.
  //! The backward passes run the same nodes inside their own loop (one sweep over A_k, B_k
  //! instead of two); this standalone pass is for when none of them completed.
  void adjoint_gradient();
  void begin_costate();
  //! Both backward passes' start at k = N: S_N = Qf, v_N = p_N (eq. 16), the costate pass begun.
  void begin_backward();
  //! Node k of the costate pass; `penalty`: ws_.pg holds dt times the penalty gradient at x_k.
  void costate_node(int k, const MatSS& A, const MatSU& B, bool penalty);
  void end_costate();
  //! The costate's products at a node: gu = B^T p, gs = A^T p.
  void costate_products(const MatSS& A, const MatSU& B);
  //! The Q-function's products at a node (Tassa 2012, eq. 5, Gauss-Newton part): Q_x = A^T V_x,
  //! Q_u = B^T V_x, S A, S B, Q_xx = A^T S A (zero if joseph), Q_xu = A^T S B, Q_uu = B^T S B.
  //! Explicit Euler's A and B through their bottom block rows where the model has them (euler_blocks.hpp).
  void q_products(const MatSS& A, const MatSU& B, bool joseph);

  //! Theorem 1's backward recursion (eqs. 11-16). Stores K_k (eq. 11) and the feedforward
  //! k_k = -K_v v_{k+1} - K_u (u_k - u_ref) (eqs. 12-13). Returns false if B^T S B + dt R is not PD.
  bool backward_paper();

  //! Gauss-Newton (ddp = false) or full second-order (ddp = true) backward pass with control
  //! regularisation Q_uu + mu s I. Stores K_k (paper sign), k_k and the expected-reduction terms.
  //! Returns false when a Q_uu is not positive definite (the caller raises mu).
  bool backward_ilqr(bool ddp, Scalar mu);

  // --- Forward passes (ilqr_forward.hpp) ---

  //! Open-loop rollout of result_.u into result_.x, with A_k, B_k at every node (the model
  //! evaluates them with the step at little extra cost); returns J (NaN/Inf if it blew up).
  Scalar rollout_nominal(const VecS& x0);

  //! A_k, B_k at the nominal, when the last rollout's were a rejected candidate's.
  void linearize();

  //! Rollout with feedback: u = clamp(u_k + alpha k_k - K_k (x - x_k)) into ws_.x_new, ws_.u_new.
  //! With `derivatives` it also writes A_k, B_k of the candidate: the backward pass and the gradient
  //! no longer need the nominal's, and an accepted candidate is the next nominal, so the next
  //! iteration skips its linearisation (the value part of the dynamics, most of a step's cost, is
  //! then shared). The line search asks for them on its first trial only: after a rejected full
  //! step the trials are mostly rejected too (the paper task's backtracking iterations take 3-21),
  //! and an accepted short step is linearised once by the next iteration instead. The states are
  //! the same either way (the dynamics' value does not depend on the Jacobians being asked for).
  Scalar rollout_feedback(const VecS& x0, Scalar alpha, bool derivatives = true);

  //! Paper mode forward pass: du_k = -K dx_k + k_k on the linearised system (eqs. 8, 10), then
  //! u <- u + du and an open-loop nonlinear rollout into ws_.x_new. Sets ws_.expected to the reduction
  //! the quadratic model (eq. 9) predicts for du.
  Scalar forward_paper(const VecS& x0);

  // --- Helpers ---

  //! resolve_from stops at its iteration cap without the backward pass at the last step's trajectory (its gains are
  //! the previous pass's); every other solve makes that pass (its stopping test needs it).
  bool last_pass_skipped(int iter) const { return feedback_warm_ && iter > 0 && iter >= settings_.max_iterations; }

  //! The candidate (ws_.x_new, u_new) becomes the nominal: whole arrays swapped, or from k0_ on in a tail re-plan
  //! (the fixed head stays in the result; element swaps of Eigen objects move no heap memory).
  void swap_candidate() {
    if (k0_ == 0) {
      std::swap(result_.x, ws_.x_new);
      std::swap(result_.u, ws_.u_new);
      return;
    }
    for (int k = k0_; k <= N_; ++k) result_.x[k].swap(ws_.x_new[k]);
    for (int k = k0_; k < N_; ++k) result_.u[k].swap(ws_.u_new[k]);
  }

  void allocate();
  void reserve_history() {
    result_.cost_history.reserve(settings_.max_iterations + 2);
    result_.trace.reserve(settings_.max_iterations + 1);
  }

  void check_x0(const VecS& x0) const {
    detail::require_size(x0.size(), nx_, "IlqrSolver::solve", "x0");
    if (!x0.allFinite()) detail::require_finite(x0, "IlqrSolver::solve", "x0");
  }

  //! An expression, evaluated where it is assigned (a returned VecU is a heap temporary for Dynamic sizes).
  auto clamp(const VecU& u) const { return u.cwiseMax(lower_).cwiseMin(upper_); }

  void increase_mu(Scalar& mu, Scalar& dmu) const {
    dmu = std::max(dmu * settings_.reg_factor, settings_.reg_factor);
    mu = std::max(mu * dmu, settings_.reg_min);
  }
  void decrease_mu(Scalar& mu, Scalar& dmu) const {
    dmu = std::min(dmu / settings_.reg_factor, 1 / settings_.reg_factor);
    mu = mu * dmu;
    if (mu < settings_.reg_min) mu = 0;
  }

  //! Whether every A_k, B_k is finite. One sum of all their entries first: finite only if every entry is (a NaN or
  //! an infinity propagates, Inf - Inf being NaN); a non-finite sum of finite entries (an overflow) is told apart
  //! by the exact test. The sum vectorises; allFinite's test entry by entry, with its early exits, took 4 % of the
  //! paper's free-phase solve (perf, BENCHMARKS.md).
  bool allFinite_AB() const {
    Scalar sum = 0;
    for (int k = k0_; k < N_; ++k) sum += ws_.A[k].sum() + ws_.B[k].sum();
    if (std::isfinite(sum)) return true;
    for (int k = k0_; k < N_; ++k)
      if (!ws_.A[k].allFinite() || !ws_.B[k].allFinite()) return false;
    return true;
  }

  Model model_;
  Cost cost_;
  Scalar dt_;
  int N_;
  IlqrSettings settings_;
  int nx_ = 0, nu_ = 0;
  bool has_bounds_ = false;
  VecU lower_, upper_;                           // control bounds [N m] (nu)
  bool q_zero_ = false;                          // Q == 0 (the paper's free phase): its terms are skipped
  const RunningPenalty<NX>* penalty_ = nullptr;  // optional extra running cost (not owned)
  IterationObserver observer_;                   // optional, called once per iteration
  // resolve_from: the first optimised step (0 in every other solve) and the feedback warm start; both reset after it
  int k0_ = 0;
  bool feedback_warm_ = false;
  // The value Hessian in Joseph form (backward_ilqr), from the first Gauss-Newton pass whose Q_uu failed to
  // factor at the current mu on, until the solve ends (start() resets it).
  bool joseph_ = false;
  // Whether the last accepted step was full (alpha = 1): then the next line search's first trial computes the
  // candidate's A_k, B_k as it rolls out (the accepted rollout's derivatives are the next nominal's). After a
  // shortened step the next full trial is mostly rejected too (the clearance's active set: the paper task's
  // trace), and derivatives of a rejected candidate are wasted; an accepted one is then linearised once by the
  // next iteration, the same numbers (the same model.step at the same x_k, u_k).
  bool expect_full_step_ = true;

  Result result_;  // the nominal trajectory lives here
  Workspace ws_;   // every other buffer a solve writes (ilqr_workspace.hpp)
};

// IlqrSolver: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <class Model>
IlqrSolver<Model>::IlqrSolver(const Model& model, const Cost& cost, Scalar dt, int horizon,
                              const IlqrSettings& settings)
    : model_(model), cost_(cost), dt_(dt), N_(horizon), settings_(settings) {
  if (!(horizon >= 1)) throw InvalidArgument("IlqrSolver: horizon N must be >= 1, got " + std::to_string(horizon));
  if (!(dt > 0) || !std::isfinite(dt))
    throw InvalidArgument("IlqrSolver: dt must be > 0 and finite, got " + detail::fmt(dt));
  nx_ = model_.nx();
  nu_ = model_.nu();
  cost_.validate(nx_, nu_, "IlqrSolver");
  settings_.validate();
  q_zero_ = cost_.Q.isZero(0);
  allocate();
}

template <class Model>
auto IlqrSolver<Model>::set_control_bounds(const VecU& lower, const VecU& upper) -> void {
  detail::require_size(lower.size(), nu_, "IlqrSolver::set_control_bounds", "lower");
  detail::require_size(upper.size(), nu_, "IlqrSolver::set_control_bounds", "upper");
  for (int i = 0; i < nu_; ++i) {
    if (std::isnan(lower[i]) || std::isnan(upper[i]) || !(lower[i] <= upper[i]))
      throw InvalidArgument("IlqrSolver::set_control_bounds: need lower[" + std::to_string(i) + "] <= upper[" +
                            std::to_string(i) + "], got " + detail::fmt(lower[i]) + " and " + detail::fmt(upper[i]));
  }
  lower_ = lower;
  upper_ = upper;
  has_bounds_ = true;
}

template <class Model>
auto IlqrSolver<Model>::solve(const VecS& x0, const ControlSequence& u_init) -> const Result& {
  check_x0(x0);
  if (static_cast<int>(u_init.size()) != N_)
    throw InvalidArgument("IlqrSolver::solve: u_init must have N = " + std::to_string(N_) + " controls, got " +
                          std::to_string(u_init.size()));
  for (int k = 0; k < N_; ++k) {
    if (u_init[k].size() != nu_)
      throw InvalidArgument("IlqrSolver::solve: u_init[" + std::to_string(k) + "] must have size " +
                            std::to_string(nu_) + ", got " + std::to_string(u_init[k].size()));
    if (!u_init[k].allFinite())
      throw InvalidArgument("IlqrSolver::solve: u_init[" + std::to_string(k) + "] must be finite");
    result_.u[k] = u_init[k];
  }
  return run(x0);
}

template <class Model>
auto IlqrSolver<Model>::resolve_from(int k0, const VecS& x_k0, int max_iterations) -> const Result& {
  if (!(k0 >= 0 && k0 < N_))
    throw InvalidArgument("IlqrSolver::resolve_from: k0 must lie in [0, N - 1] = [0, " + std::to_string(N_ - 1) +
                              "], got " + std::to_string(k0),
                          "k0");
  if (!(max_iterations >= 0 && max_iterations <= settings_.max_iterations))
    throw InvalidArgument("IlqrSolver::resolve_from: max_iterations must lie in [0, settings.max_iterations = " +
                              std::to_string(settings_.max_iterations) + "] (the trace is reserved for it), got " +
                              std::to_string(max_iterations),
                          "max_iterations");
  check_x0(x_k0);
  // The tail's settings for this call only, restored however it ends (an observer may throw).
  struct Restore {
    IlqrSolver& s;
    int max_iterations;
    ~Restore() {
      s.settings_.max_iterations = max_iterations;
      s.k0_ = 0;
      s.feedback_warm_ = false;
    }
  } restore{*this, settings_.max_iterations};
  settings_.max_iterations = max_iterations;
  k0_ = k0;
  feedback_warm_ = true;
  return run(x_k0);
}

template <class Model>
auto IlqrSolver<Model>::running(const VecS& x, const VecU& u, int k) const -> Scalar {
  // Q == 0 (the paper's free phase): skip its nx x nx product (adds exact zeros otherwise).
  Scalar c = q_zero_ ? Scalar(0.5) * dt_ * detail::quadratic_form(cost_.R, u - cost_.u_ref) : cost_.running(x, u, dt_);
  if (penalty_) c += dt_ * penalty_->value(x, k);
  return c;
}

template <class Model>
auto IlqrSolver<Model>::penalty_derivatives(const VecS& x, int k) -> bool {
  if (!penalty_) return false;
  ws_.pg.setZero();
  ws_.pH.setZero();
  penalty_->accumulate(x, k, dt_, ws_.pg, ws_.pH);
  return true;
}

//! The result's arrays and the workspace, sized once: nothing else in the solver allocates (the
//! trace and history are reserved for max_iterations, again by set_settings).
template <class Model>
auto IlqrSolver<Model>::allocate() -> void {
  const VecU zu = VecU::Zero(nu_);
  result_.x.assign(N_ + 1, VecS::Zero(nx_));
  result_.u.assign(N_, zu);
  result_.K.assign(N_, MatUS::Zero(nu_, nx_));
  result_.k.assign(N_, zu);
  lower_ = VecU::Constant(nu_, -std::numeric_limits<Scalar>::infinity());
  upper_ = VecU::Constant(nu_, std::numeric_limits<Scalar>::infinity());
  ws_.resize(nx_, nu_, N_);
  reserve_history();
}

template <class Model>
auto IlqrSolver<Model>::run(const VecS& x0) -> const Result& {
  if (has_bounds_ && settings_.mode == IlqrMode::Paper)
    throw InvalidArgument("IlqrSolver::solve: control bounds need settings.mode robust or ddp, got paper");
  const Scalar J = start(x0);
  if (!std::isfinite(J)) return finish(IlqrStatus::NonFinite);
  return settings_.mode == IlqrMode::Paper ? run_paper(x0, J) : run_regularised(x0, J);
}

template <class Model>
auto IlqrSolver<Model>::start(const VecS& x0) -> Scalar {
  ws_.dtQ = dt_ * cost_.Q;
  ws_.dtR = dt_ * cost_.R;
  q_zero_ = cost_.Q.isZero(0);
  result_.mode = settings_.mode;
  joseph_ = false;
  expect_full_step_ = true;
  result_.dt = dt_;
  result_.iterations = 0;
  result_.cost_history.clear();
  result_.trace.clear();
  Scalar J;
  if (feedback_warm_) {
    // resolve_from: the last solution's feedback law from x0 (alpha = 0: no feedforward step), taken as the nominal
    // unless it blows up (then the old nominal and its gains stay, and run() reports NonFinite).
    J = rollout_feedback(x0, 0);
    result_.cost_history.push_back(J);
    result_.cost = J;
    if (!std::isfinite(J)) return J;
    swap_candidate();
    ws_.derivatives_current = ws_.candidate_derivatives;  // the rollout's A_k, B_k are the new nominal's
  } else {
    if (has_bounds_)
      for (auto& u : result_.u) u = clamp(u);
    J = rollout_nominal(x0);
    result_.cost_history.push_back(J);
    result_.cost = J;
  }
  for (int k = k0_; k < N_; ++k) {
    result_.k[k].setZero();
    result_.K[k].setZero();
  }
  ws_.gradient_norm = ws_.relative_gradient = std::numeric_limits<Scalar>::quiet_NaN();
  return J;
}

template <class Model>
auto IlqrSolver<Model>::run_paper(const VecS& x0, Scalar J) -> const Result& {
  using clock = std::chrono::steady_clock;
  bool small_step = false;  // the last full step changed J by <= cost_tolerance * J
  for (int iter = 0;; ++iter) {
    if (last_pass_skipped(iter)) return finish(IlqrStatus::IterationLimit);
    IlqrIteration info;
    if (!begin_iteration(iter, J, info)) return finish(IlqrStatus::NonFinite);
    // Backward recursion (eqs. 11-16); it computes the gradient as it goes.
    auto t0 = clock::now();
    const bool ok = backward_paper();
    info.backward_s = detail::seconds_since(t0);
    if (!ok) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::NonFinite);
    }
    info.regularization = settings_.reg_init;  // never applied in this mode: the trace shows the setting
    info.gradient_norm = ws_.gradient_norm;
    info.relative_gradient = ws_.relative_gradient;
    info.cost = J;
    if (stopping_criteria(small_step)) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::Converged);
    }
    if (iter >= settings_.max_iterations) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::IterationLimit);
    }
    // The step of eq. 10 on the linearised system, then the nonlinear rollout: always taken.
    t0 = clock::now();
    const Scalar J_new = forward_paper(x0);
    info.line_search_trials = 1;
    info.step = 1;
    info.expected_change = ws_.expected;
    info.forward_s = detail::seconds_since(t0);
    if (!std::isfinite(J_new)) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::NonFinite);
    }
    small_step = accept_step(J, J_new, info);
  }
}

template <class Model>
auto IlqrSolver<Model>::run_regularised(const VecS& x0, Scalar J) -> const Result& {
  using clock = std::chrono::steady_clock;
  Scalar mu = settings_.reg_init, dmu = 1;
  bool small_step = false;  // the last accepted full step changed J by <= cost_tolerance * J
  // Second-order terms tried first: always in Ddp, in Robust from its end game on.
  bool second_order = settings_.mode == IlqrMode::Ddp;
  Scalar last_change = std::numeric_limits<Scalar>::infinity();  // the previous accepted reduction
  int stalls = 0;
  for (int iter = 0;; ++iter) {
    if (last_pass_skipped(iter)) return finish(IlqrStatus::IterationLimit);
    IlqrIteration info;
    if (!begin_iteration(iter, J, info)) return finish(IlqrStatus::NonFinite);
    auto t0 = clock::now();
    const bool ok = compute_direction(mu, dmu, second_order, info);
    info.backward_s = detail::seconds_since(t0);
    info.regularization = mu;
    info.gradient_norm = ws_.gradient_norm;
    info.relative_gradient = ws_.relative_gradient;
    info.cost = J;
    if (!ok) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::LineSearchFailed);
    }
    const Scalar noise = round_off(J);
    if (stopping_criteria(small_step, J, noise)) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::Converged);
    }
    if (iter >= settings_.max_iterations) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::IterationLimit);
    }
    t0 = clock::now();
    // Robust's end game tries the second-order step at alpha = 1 only: a Newton step that fails
    // there is not in Newton's region, and the iteration is redone with Gauss-Newton (below), so
    // that the end game never takes the solve off Gauss-Newton's path with a short Newton step.
    const bool newton_trial = settings_.mode == IlqrMode::Robust && info.second_order;
    const StepTrial trial = try_step(x0, J, noise, newton_trial ? 1 : settings_.max_line_search, info);
    info.forward_s = detail::seconds_since(t0);
    switch (trial.outcome) {
      case StepOutcome::Accepted:
        small_step = accept_step(J, trial.cost, info);
        if (settings_.mode == IlqrMode::Robust) end_game(info, second_order, last_change, stalls);
        decrease_mu(mu, dmu);
        break;
      case StepOutcome::AtRoundOff:  // no verifiable decrease left: the nominal is the optimum
        result_.trace.push_back(info);
        return finish(IlqrStatus::Converged);
      case StepOutcome::Rejected:
        result_.trace.push_back(info);
        if (settings_.mode == IlqrMode::Robust) end_game(info, second_order, last_change, stalls);
        if (newton_trial) break;  // back to Gauss-Newton at the same mu (end_game switched it off)
        increase_mu(mu, dmu);
        if (mu > settings_.reg_max) return finish(IlqrStatus::LineSearchFailed);
        break;
    }
  }
}

template <class Model>
auto IlqrSolver<Model>::begin_iteration(int iter, Scalar J, IlqrIteration& info) -> bool {
  if (observer_) observer_(iter, J);
  info.iteration = iter;
  const auto t0 = std::chrono::steady_clock::now();
  if (!ws_.derivatives_current) linearize();  // else the accepted rollout computed them
  info.derivatives_s = detail::seconds_since(t0);
  return allFinite_AB();
}

template <class Model>
auto IlqrSolver<Model>::compute_direction(Scalar& mu, Scalar& dmu, bool second_order, IlqrIteration& info) -> bool {
  bool ok = false;
  for (;;) {
    // Ddp (and Robust's end game): full second order where its Q_uu is positive definite at
    // this mu; where it is not (far from the optimum the f_xx terms dominate dt R), this
    // iteration falls back to the Gauss-Newton pass instead of inflating mu.
    info.second_order = second_order;
    ok = info.second_order && backward_ilqr(true, mu);
    if (!ok) {
      info.second_order = false;
      ok = backward_ilqr(false, mu);
      if (!ok && !joseph_) {
        // Gauss-Newton's Q_uu = B^T V' B + dt R is positive definite in exact arithmetic: a failed
        // factor is round-off in V' (see backward_ilqr's `joseph_`). Redo the pass in Joseph form,
        // for the rest of the solve, before damping the step with mu.
        joseph_ = true;
        ok = backward_ilqr(false, mu);
      }
    }
    if (ok) break;
    increase_mu(mu, dmu);
    if (mu > settings_.reg_max) break;
  }
  if (!ok) adjoint_gradient();  // else the completed backward pass computed it
  return ok;
}

template <class Model>
auto IlqrSolver<Model>::stopping_criteria(bool small_step) const -> bool {
  return ws_.relative_gradient <= settings_.gradient_tolerance || small_step;
}

template <class Model>
auto IlqrSolver<Model>::stopping_criteria(bool small_step, Scalar J, Scalar noise) const -> bool {
  const Scalar expected_full = -(ws_.dV1 + ws_.dV2);
  // Without the round-off floor the line search shrinks alpha on noise (seen with cost_tolerance 1e-15).
  const bool tiny_model_step = expected_full <= std::max(settings_.cost_tolerance * J, noise);
  return stopping_criteria(small_step) || tiny_model_step;
}

template <class Model>
auto IlqrSolver<Model>::round_off(Scalar J) const -> Scalar {
  // A predicted reduction below this cannot be told from noise by comparing costs.
  return std::numeric_limits<Scalar>::epsilon() * std::sqrt(Scalar(N_ - k0_ + 1)) * std::abs(J);
}

template <class Model>
auto IlqrSolver<Model>::try_step(const VecS& x0, Scalar J, Scalar noise, int trials, IlqrIteration& info)
    -> StepTrial {
  const IlqrSettings& st = settings_;
  Scalar alpha = 1, J_new = 0;
  for (int ls = 0; ls < trials; ++ls, alpha *= st.line_search_factor) {
    J_new = rollout_feedback(x0, alpha, ls == 0 && expect_full_step_);
    info.line_search_trials = ls + 1;
    const Scalar expected = -(alpha * ws_.dV1 + alpha * alpha * ws_.dV2);
    const Scalar actual = J - J_new;
    if (std::isfinite(J_new) && actual >= 0 && actual >= st.armijo * expected) {
      info.step = alpha;
      info.expected_change = expected;
      return {StepOutcome::Accepted, J_new};
    }
    if (std::isfinite(J_new) && expected <= noise) return {StepOutcome::AtRoundOff, J_new};
  }
  return {StepOutcome::Rejected, J_new};
}

template <class Model>
auto IlqrSolver<Model>::accept_step(Scalar& J, Scalar J_new, IlqrIteration& info) -> bool {
  const Scalar change = J - J_new;
  expect_full_step_ = info.step == 1;
  swap_candidate();
  ws_.derivatives_current = ws_.candidate_derivatives;  // then the rollout's A_k, B_k are the new nominal's
  const bool small_step = info.step == 1 && std::abs(change) <= settings_.cost_tolerance * std::abs(J_new);
  J = J_new;
  ++result_.iterations;
  info.cost = J;
  info.cost_change = change;
  result_.cost_history.push_back(J);
  result_.cost = J;
  result_.trace.push_back(info);
  return small_step;
}

template <class Model>
auto IlqrSolver<Model>::finish(IlqrStatus s) -> const Result& {
  result_.status = s;
  result_.gradient_norm = ws_.gradient_norm;
  result_.relative_gradient = ws_.relative_gradient;
  return result_;
}

//! The finger's iLQR: explicit-Euler chain dynamics (eq. 8) with N joints (fixed or Dynamic).
template <int N>
using Ilqr = IlqrSolver<EulerChainModel<N>>;

}  // namespace finger_lq

// The passes over the horizon: member definitions of IlqrSolver, one concept a file.
#include "finger_lq/control/ilqr_backward.hpp"
#include "finger_lq/control/ilqr_forward.hpp"

namespace finger_lq {

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_ILQR_INSTANTIATIONS(EXTERN, N)         \
  EXTERN template struct IlqrWorkspace<state_dim(N), N>; \
  EXTERN template class IlqrSolver<EulerChainModel<N>>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_ILQR_INSTANTIATIONS(extern, 3)
FINGER_LQ_ILQR_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
