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
//!    Tassa's adaptive schedule (Tassa, Erez, Todorov, IROS 2012).
//!  - Ddp: as Robust, plus the dynamics' second derivatives contracted with the value gradient
//!    V_x at k+1 in Q_xx and Q_ux (full second-order DDP). An iteration whose second-order Q_uu
//!    is not positive definite at the current mu uses the Gauss-Newton pass instead (trace:
//!    `second_order`), so far from the optimum it behaves like Robust and near it like Newton.
//!
//! Sign convention (the paper's): the feedback law is u(x, k) = u_k - K_k (x - x_k); `k_k` is the
//! feedforward step of the last backward pass (zero at an unconstrained optimum).
//!
//! Every stopping test is relative (the paper's optimum cost is about 1e-9):
//!  - gradient: max_k |dJ/du_k|_inf <= gradient_tolerance * max_k max(|dt R (u_k - u_ref)|_inf, |B_k^T p_{k+1}|_inf),
//!    with dJ/du_k = dt R (u_k - u_ref) + B_k^T p_{k+1} from an adjoint pass (p: the costate);
//!    the two terms cancel at a stationary point, so the bound is relative to their own scale;
//!  - expected reduction of a full step <= cost_tolerance * J;
//!  - an accepted full step (alpha = 1) changed J by <= cost_tolerance * J;
//!  - the expected reduction is below J's own round-off, sqrt(N + 1) eps J (a floor under the
//!    expected-reduction test, and a stop for the line search instead of shrinking alpha on noise).
//! On convergence the last backward pass is at the returned trajectory, so K_k and k_k belong to it.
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

#include "finger_lq/control/box_qp.hpp"
#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/control/ilqr_result.hpp"
#include "finger_lq/control/ilqr_settings.hpp"
#include "finger_lq/control/quadratic_cost.hpp"
#include "finger_lq/control/running_penalty.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/spd_factor.hpp"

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

  const Result& result() const { return result_; }

  //! The total discrete cost of a trajectory (N+1 states, N controls).
  Scalar total_cost(const std::vector<VecS>& x, const std::vector<VecU>& u) const {
    Scalar J = cost_.terminal(x[N_]);
    for (int k = 0; k < N_; ++k) J += running(x[k], u[k], k);
    return J;
  }

 private:
  //! Running cost of step k: eq. 9's quadratic term plus dt times the penalty, if any.
  Scalar running(const VecS& x, const VecU& u, int k) const;
  //! pg_ = dt * penalty gradient, pH_ = dt * its Hessian at (x, k); false (and untouched) without one.
  bool penalty_derivatives(const VecS& x, int k);

  void allocate();
  void reserve_history() {
    result_.cost_history.reserve(settings_.max_iterations + 2);
    result_.trace.reserve(settings_.max_iterations + 1);
  }

  void check_x0(const VecS& x0) const {
    detail::require_size(x0.size(), nx_, "IlqrSolver::solve", "x0");
    if (!x0.allFinite()) detail::require_finite(x0, "IlqrSolver::solve", "x0");
  }

  VecU clamp(const VecU& u) const { return u.cwiseMax(lower_).cwiseMin(upper_); }

  //! Open-loop rollout of result_.u into result_.x, with A_k, B_k at every node (the model
  //! evaluates them with the step at little extra cost); returns J (NaN/Inf if it blew up).
  Scalar rollout_nominal(const VecS& x0);

  void linearize() {
    for (int k = 0; k < N_; ++k) model_.step(result_.x[k], result_.u[k], dt_, tmp_s_, &A_[k], &B_[k]);
    derivatives_current_ = true;
  }

  //! The costate pass p_N = Qf (x_N - x*), p_k = dt Q (x_k - x_ref) + A_k^T p_{k+1}, giving
  //! dJ/du_k = dt R (u_k - u_ref) + B_k^T p_{k+1}. Sets gradient_norm_ and relative_gradient_.
  //! The backward passes run the same nodes inside their own loop (one sweep over A_k, B_k
  //! instead of two); this standalone pass is for when none of them completed.
  void adjoint_gradient() {
    begin_costate();
    for (int k = N_ - 1; k >= 0; --k) costate_node(k, A_[k], B_[k], penalty_derivatives(result_.x[k], k));
    end_costate();
  }
  void begin_costate() {
    p_.noalias() = cost_.Qf * (result_.x[N_] - cost_.x_target);
    gmax_ = gscale_ = 0;
  }
  //! Node k of the costate pass; `penalty`: pg_ holds dt times the penalty gradient at x_k.
  void costate_node(int k, const MatSS& A, const MatSU& B, bool penalty);
  void end_costate() {
    gradient_norm_ = gmax_;
    relative_gradient_ = gmax_ == 0 ? 0 : (gscale_ > 0 ? gmax_ / gscale_ : std::numeric_limits<Scalar>::infinity());
  }

  //! Theorem 1's backward recursion (eqs. 11-16). Stores K_k (eq. 11) and the feedforward
  //! k_k = -K_v v_{k+1} - K_u (u_k - u_ref) (eqs. 12-13). Returns false if B^T S B + dt R is not PD.
  bool backward_paper();

  //! Gauss-Newton (ddp = false) or full second-order (ddp = true) backward pass with control
  //! regularisation Q_uu + mu s I. Stores K_k (paper sign), k_k and the expected-reduction terms.
  //! Returns false when a Q_uu is not positive definite (the caller raises mu).
  bool backward_ilqr(bool ddp, Scalar mu);

  //! Rollout with feedback: u = clamp(u_k + alpha k_k - K_k (x - x_k)) into x_new_, u_new_.
  //! It also writes A_k, B_k of the candidate: the backward pass and the gradient no longer need
  //! the nominal's, and an accepted candidate is the next nominal, so the next iteration skips its
  //! linearisation (the value part of the dynamics, most of a step's cost, is then shared).
  Scalar rollout_feedback(const VecS& x0, Scalar alpha);

  //! Paper mode forward pass: du_k = -K dx_k + k_k on the linearised system (eqs. 8, 10), then
  //! u <- u + du and an open-loop nonlinear rollout into x_new_. Sets expected_ to the reduction
  //! the quadratic model (eq. 9) predicts for du.
  Scalar forward_paper(const VecS& x0);

  void increase_mu(Scalar& mu, Scalar& dmu) const {
    dmu = std::max(dmu * settings_.reg_factor, settings_.reg_factor);
    mu = std::max(mu * dmu, settings_.reg_min);
  }
  void decrease_mu(Scalar& mu, Scalar& dmu) const {
    dmu = std::min(dmu / settings_.reg_factor, 1 / settings_.reg_factor);
    mu = mu * dmu;
    if (mu < settings_.reg_min) mu = 0;
  }

  const Result& run(const VecS& x0);

  bool allFinite_AB() const {
    for (int k = 0; k < N_; ++k)
      if (!A_[k].allFinite() || !B_[k].allFinite()) return false;
    return true;
  }

  const Result& finish(IlqrStatus s);

  Model model_;
  Cost cost_;
  Scalar dt_;
  int N_;
  IlqrSettings settings_;
  int nx_ = 0, nu_ = 0;
  bool has_bounds_ = false;
  VecU lower_, upper_;  // control bounds [N m] (nu)

  Result result_;                                // the nominal trajectory lives here
  std::vector<VecS> x_new_;                      // candidate states (N+1)
  std::vector<VecU> u_new_;                      // candidate controls (N)
  std::vector<VecS> dx_;                         // linearised deviations of paper mode (N+1)
  std::vector<MatSS> A_;                         // df/dx at the nominal (N, nx x nx)
  std::vector<MatSU> B_;                         // df/du at the nominal (N, nx x nu)
  bool derivatives_current_ = false;             // A_, B_ belong to the nominal (else to the last candidate)
  VecS Vx_, p_, Qx_, tmp_s_, pg_;                // (nx); pg_: dt * penalty gradient
  MatSS pH_;                                     // dt * penalty Hessian (nx x nx)
  const RunningPenalty<NX>* penalty_ = nullptr;  // optional extra running cost (not owned)
  IterationObserver observer_;                   // optional, called once per iteration
  MatSS Vxx_, Qxx_, Hxx_, SA_;                   // (nx x nx)
  MatSU SB_;                                     // (nx x nu)
  MatUS Qux_, Hux_;                              // (nu x nx)
  MatSU Qxu_;                                    // Q_ux^T of backward_ilqr (nx x nu)
  MatUU Quu_, Quu_reg_;                          // (nu x nu)
  MatSS dtQ_;                                    // dt Q, eq. 9's per-step state weight (nx x nx)
  MatUU dtR_;                                    // dt R, eq. 9's per-step control weight (nu x nu)
  bool q_zero_ = false;                          // Q == 0 (the paper's free phase): its terms are skipped
  VecU Qu_, du_, tmp_u_;                         // (nu)
  BoxQp<NU> box_;                                // control-limited backward pass
  SpdFactor<NU> chol_;                           // factor of Q_uu (+ mu s I): K and k by substitution
  Scalar dV1_ = 0, dV2_ = 0, expected_ = 0;
  Scalar gradient_norm_ = 0, relative_gradient_ = 0;
  VecS gs_;                       // costate pass scratch (nx)
  VecU gu_, gr_;                  // costate pass scratch (nu)
  Scalar gmax_ = 0, gscale_ = 0;  // costate pass running max of |dJ/du_k| and of its scale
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
auto IlqrSolver<Model>::running(const VecS& x, const VecU& u, int k) const -> Scalar {
  // Q == 0 (the paper's free phase): skip its nx x nx product (adds exact zeros otherwise).
  Scalar c =
      q_zero_ ? Scalar(0.5) * dt_ * (u - cost_.u_ref).dot(cost_.R * (u - cost_.u_ref)) : cost_.running(x, u, dt_);
  if (penalty_) c += dt_ * penalty_->value(x, k);
  return c;
}

template <class Model>
auto IlqrSolver<Model>::penalty_derivatives(const VecS& x, int k) -> bool {
  if (!penalty_) return false;
  pg_.setZero();
  pH_.setZero();
  penalty_->accumulate(x, k, dt_, pg_, pH_);
  return true;
}

template <class Model>
auto IlqrSolver<Model>::allocate() -> void {
  const VecS zs = VecS::Zero(nx_);
  const VecU zu = VecU::Zero(nu_);
  result_.x.assign(N_ + 1, zs);
  result_.u.assign(N_, zu);
  result_.K.assign(N_, MatUS::Zero(nu_, nx_));
  result_.k.assign(N_, zu);
  x_new_.assign(N_ + 1, zs);
  u_new_.assign(N_, zu);
  dx_.assign(N_ + 1, zs);
  A_.assign(N_, MatSS::Zero(nx_, nx_));
  B_.assign(N_, MatSU::Zero(nx_, nu_));
  lower_ = VecU::Constant(nu_, -std::numeric_limits<Scalar>::infinity());
  upper_ = VecU::Constant(nu_, std::numeric_limits<Scalar>::infinity());
  // Per-node scratch for the backward pass.
  Vx_ = zs;
  p_ = zs;
  Qx_ = zs;
  tmp_s_ = zs;
  pg_ = zs;
  pH_ = MatSS::Zero(nx_, nx_);
  Vxx_ = MatSS::Zero(nx_, nx_);
  Qxx_ = MatSS::Zero(nx_, nx_);
  Hxx_ = MatSS::Zero(nx_, nx_);
  SA_ = MatSS::Zero(nx_, nx_);
  SB_ = MatSU::Zero(nx_, nu_);
  Qux_ = MatUS::Zero(nu_, nx_);
  Qxu_ = MatSU::Zero(nx_, nu_);
  Hux_ = MatUS::Zero(nu_, nx_);
  Quu_ = MatUU::Zero(nu_, nu_);
  Quu_reg_ = MatUU::Zero(nu_, nu_);
  dtQ_ = MatSS::Zero(nx_, nx_);
  dtR_ = MatUU::Zero(nu_, nu_);
  Qu_ = zu;
  gs_ = zs;
  gu_ = gr_ = zu;
  du_ = zu;
  tmp_u_ = zu;
  box_.resize(nu_);
  chol_.compute(MatUU::Identity(nu_, nu_));  // sizes the factor (Dynamic: the one allocation)
  reserve_history();
}

template <class Model>
auto IlqrSolver<Model>::rollout_nominal(const VecS& x0) -> Scalar {
  result_.x[0] = x0;
  Scalar J = 0;
  for (int k = 0; k < N_; ++k) {
    model_.step(result_.x[k], result_.u[k], dt_, result_.x[k + 1], &A_[k], &B_[k]);
    J += running(result_.x[k], result_.u[k], k);
  }
  derivatives_current_ = true;
  return J + cost_.terminal(result_.x[N_]);
}

template <class Model>
auto IlqrSolver<Model>::costate_node(int k, const MatSS& A, const MatSU& B, bool penalty) -> void {
  gu_.noalias() = B.transpose() * p_;
  gr_.noalias() = dt_ * (cost_.R * (result_.u[k] - cost_.u_ref));
  gscale_ = std::max({gscale_, gu_.template lpNorm<Eigen::Infinity>(), gr_.template lpNorm<Eigen::Infinity>()});
  gu_ += gr_;
  if (has_bounds_) {
    // Projected gradient: a component held at a bound and pushing outward is stationary (KKT).
    for (int i = 0; i < nu_; ++i)
      if ((result_.u[k][i] <= lower_[i] && gu_[i] > 0) || (result_.u[k][i] >= upper_[i] && gu_[i] < 0)) gu_[i] = 0;
  }
  gmax_ = std::max(gmax_, gu_.template lpNorm<Eigen::Infinity>());
  gs_.noalias() = A.transpose() * p_;
  p_ = gs_;
  if (!q_zero_) p_.noalias() += dtQ_ * (result_.x[k] - cost_.x_ref);
  if (penalty) p_ += pg_;
}

template <class Model>
auto IlqrSolver<Model>::backward_paper() -> bool {
  Vxx_ = cost_.Qf;                                              // S_N (eq. 16)
  Vx_.noalias() = cost_.Qf * (result_.x[N_] - cost_.x_target);  // v_N (eq. 16)
  begin_costate();
  for (int k = N_ - 1; k >= 0; --k) {
    const MatSS& A = A_[k];
    const MatSU& B = B_[k];
    const bool penalty = penalty_derivatives(result_.x[k], k);
    costate_node(k, A, B, penalty);
    SB_.noalias() = Vxx_ * B;
    Quu_.noalias() = B.transpose() * SB_;
    Quu_ += dt_ * cost_.R;  // B^T S_{k+1} B + R (eqs. 11-13)
    if (!chol_.compute(Quu_)) return false;
    SA_.noalias() = Vxx_ * A;
    Qux_.noalias() = B.transpose() * SA_;  // B^T S_{k+1} A
    result_.K[k] = Qux_;
    chol_.solve_in_place(result_.K[k]);                              // K (eq. 11)
    du_.noalias() = dt_ * (cost_.R * (result_.u[k] - cost_.u_ref));  // R u_k
    tmp_u_.noalias() = B.transpose() * Vx_;                          // B^T v_{k+1}
    tmp_u_ += du_;
    result_.k[k] = -tmp_u_;
    chol_.solve_in_place(result_.k[k]);  // -K_v v_{k+1} - K_u u_k (eqs. 10, 12, 13)
    // v_k = (A - B K)^T v_{k+1} - K^T R u_k + Q x_k (eq. 15)
    tmp_s_.noalias() = A.transpose() * Vx_;
    tmp_s_.noalias() -= result_.K[k].transpose() * (B.transpose() * Vx_);
    tmp_s_.noalias() -= result_.K[k].transpose() * du_;
    Vx_.noalias() = tmp_s_ + dt_ * (cost_.Q * (result_.x[k] - cost_.x_ref));
    // S_k = A^T S_{k+1} (A - B K) + Q (eq. 14), symmetrised against round-off
    Qxx_.noalias() = A.transpose() * SA_;
    Qxx_.noalias() -= (A.transpose() * SB_) * result_.K[k];
    Vxx_ = Scalar(0.5) * (Qxx_ + Qxx_.transpose()) + dt_ * cost_.Q;
    if (penalty) {  // the penalty's share of Q x_k and Q (eqs. 14-15)
      Vx_ += pg_;
      Vxx_ += pH_;
    }
  }
  end_costate();
  return true;
}

template <class Model>
auto IlqrSolver<Model>::backward_ilqr(bool ddp, Scalar mu) -> bool {
  const Scalar s = dtR_.diagonal().maxCoeff();
  // Unregularised and unbounded, K = Q_uu^-1 Q_ux exactly, so K^T Q_uu = Q_ux^T and the value
  // update simplifies (Vx = Qx - K^T Qu, Vxx = Qxx - Qux^T K): two products fewer per node.
  const bool exact = mu == 0 && !has_bounds_;
  Vxx_ = cost_.Qf;
  Vx_.noalias() = cost_.Qf * (result_.x[N_] - cost_.x_target);
  dV1_ = dV2_ = 0;
  begin_costate();
  for (int k = N_ - 1; k >= 0; --k) {
    const MatSS& A = A_[k];
    const MatSU& B = B_[k];
    const bool penalty = penalty_derivatives(result_.x[k], k);
    costate_node(k, A, B, penalty);
    // Q-function derivatives (Tassa 2012, eq. 5; Gauss-Newton drops the f_xx terms)
    Qx_.noalias() = A.transpose() * Vx_;
    if (!q_zero_) Qx_.noalias() += dtQ_ * (result_.x[k] - cost_.x_ref);
    Qu_.noalias() = B.transpose() * Vx_;
    du_ = result_.u[k] - cost_.u_ref;
    Qu_.noalias() += dtR_ * du_;
    SA_.noalias() = Vxx_ * A;
    SB_.noalias() = Vxx_ * B;
    Qxx_.noalias() = A.transpose() * SA_;
    if (!q_zero_) Qxx_ += dtQ_;
    if (penalty) {
      Qx_ += pg_;
      Qxx_ += pH_;
    }
    // Q_ux held transposed (nx x nu): the value update's rank-nu products then read whole
    // columns (Eigen vectorises those), not rows of a transpose.
    Qxu_.noalias() = SA_.transpose() * B;
    Quu_.noalias() = B.transpose() * SB_;
    Quu_ += dtR_;
    if (ddp) {
      model_.second_order(result_.x[k], result_.u[k], dt_, Vx_, Hxx_, Hux_);
      Qxx_ += Hxx_;
      Qxu_ += Hux_.transpose();
    }
    Quu_reg_ = Quu_;
    Quu_reg_.diagonal().array() += mu * s;
    MatUS& K = result_.K[k];
    VecU& kff = result_.k[k];
    if (has_bounds_) {
      // Control-limited DDP (Tassa, Mansard, Todorov, ICRA 2014): box QP on the step, warm
      // started from the previous feedforward; clamped rows get no feedback. See `full_box`.
      VecU lo = lower_ - result_.u[k], hi = upper_ - result_.u[k];
      if (!settings_.full_box) {
        for (int i = 0; i < nu_; ++i) {
          lo[i] = lo[i] >= 0 ? Scalar(0) : -std::numeric_limits<Scalar>::infinity();
          hi[i] = hi[i] <= 0 ? Scalar(0) : std::numeric_limits<Scalar>::infinity();
        }
      }
      if (!box_.solve(Quu_reg_, Qu_, lo, hi, kff)) return false;
      K = box_.llt.solve(Qxu_.transpose());
      for (int i = 0; i < nu_; ++i)
        if (!box_.free[i]) K.row(i).setZero();
    } else {
      if (!chol_.compute(Quu_reg_)) return false;
      kff = -Qu_;
      chol_.solve_in_place(kff);
      K = Qxu_.transpose();
      chol_.solve_in_place(K);  // paper sign: u = u_k + k - K (x - x_k)
    }
    if (!kff.allFinite() || !K.allFinite()) return false;
    dV1_ += kff.dot(Qu_);
    dV2_ += Scalar(0.5) * kff.dot(Quu_ * kff);
    if (exact) {
      Vx_ = Qx_;
      Vx_.noalias() -= K.transpose() * Qu_;
      Qxx_.noalias() -= Qxu_ * K;
      Vxx_ = Scalar(0.5) * (Qxx_ + Qxx_.transpose());
      continue;
    }
    // Value function (Tassa 2012, eq. 11) with Kt = -K.
    tmp_u_.noalias() = Quu_ * kff;
    Vx_ = Qx_;
    Vx_.noalias() -= K.transpose() * tmp_u_;
    Vx_.noalias() -= K.transpose() * Qu_;
    Vx_.noalias() += Qxu_ * kff;
    SB_.noalias() = K.transpose() * Quu_;  // reuse (nx x nu)
    Qxx_.noalias() += SB_ * K;
    Qxx_.noalias() -= K.transpose() * Qxu_.transpose();
    Qxx_.noalias() -= Qxu_ * K;
    Vxx_ = Scalar(0.5) * (Qxx_ + Qxx_.transpose());
  }
  end_costate();
  return true;
}

template <class Model>
auto IlqrSolver<Model>::rollout_feedback(const VecS& x0, Scalar alpha) -> Scalar {
  derivatives_current_ = false;  // A_, B_ now belong to the candidate, not the nominal
  x_new_[0] = x0;
  Scalar J = 0;
  for (int k = 0; k < N_; ++k) {
    tmp_s_ = x_new_[k] - result_.x[k];
    u_new_[k] = result_.u[k] + alpha * result_.k[k];
    u_new_[k].noalias() -= result_.K[k] * tmp_s_;
    if (has_bounds_) u_new_[k] = clamp(u_new_[k]);
    model_.step(x_new_[k], u_new_[k], dt_, x_new_[k + 1], &A_[k], &B_[k]);
    J += running(x_new_[k], u_new_[k], k);
    if (!std::isfinite(J)) return J;
  }
  return J + cost_.terminal(x_new_[N_]);
}

template <class Model>
auto IlqrSolver<Model>::forward_paper(const VecS& x0) -> Scalar {
  dx_[0].setZero();
  Scalar pred = 0;  // change of the quadratic model, J_lin(du) - J(0)
  for (int k = 0; k < N_; ++k) {
    du_ = result_.k[k];
    du_.noalias() -= result_.K[k] * dx_[k];
    u_new_[k] = result_.u[k] + du_;
    tmp_s_.noalias() = cost_.Q * (result_.x[k] - cost_.x_ref);
    tmp_u_.noalias() = cost_.R * (result_.u[k] - cost_.u_ref);
    pred += dt_ * (tmp_s_.dot(dx_[k]) + Scalar(0.5) * dx_[k].dot(cost_.Q * dx_[k]) + tmp_u_.dot(du_) +
                   Scalar(0.5) * du_.dot(cost_.R * du_));
    if (penalty_derivatives(result_.x[k], k)) pred += pg_.dot(dx_[k]) + Scalar(0.5) * dx_[k].dot(pH_ * dx_[k]);
    dx_[k + 1].noalias() = A_[k] * dx_[k];
    dx_[k + 1].noalias() += B_[k] * du_;
  }
  tmp_s_.noalias() = cost_.Qf * (result_.x[N_] - cost_.x_target);
  pred += tmp_s_.dot(dx_[N_]) + Scalar(0.5) * dx_[N_].dot(cost_.Qf * dx_[N_]);
  expected_ = -pred;
  // The open-loop rollout writes the new nominal's A_k, B_k (as rollout_feedback does); the
  // linearised propagation above was the last use of the old ones.
  derivatives_current_ = false;
  x_new_[0] = x0;
  Scalar J = 0;
  for (int k = 0; k < N_; ++k) {
    model_.step(x_new_[k], u_new_[k], dt_, x_new_[k + 1], &A_[k], &B_[k]);
    J += running(x_new_[k], u_new_[k], k);
  }
  return J + cost_.terminal(x_new_[N_]);
}

template <class Model>
auto IlqrSolver<Model>::run(const VecS& x0) -> const Result& {
  using clock = std::chrono::steady_clock;
  const IlqrSettings& st = settings_;
  if (has_bounds_ && st.mode == IlqrMode::Paper)
    throw InvalidArgument("IlqrSolver::solve: control bounds need settings.mode robust or ddp, got paper");
  dtQ_ = dt_ * cost_.Q;
  dtR_ = dt_ * cost_.R;
  q_zero_ = cost_.Q.isZero(0);
  result_.mode = st.mode;
  result_.dt = dt_;
  result_.iterations = 0;
  result_.cost_history.clear();
  result_.trace.clear();
  if (has_bounds_)
    for (auto& u : result_.u) u = clamp(u);
  for (auto& kk : result_.k) kk.setZero();
  for (auto& K : result_.K) K.setZero();
  Scalar J = rollout_nominal(x0);
  result_.cost_history.push_back(J);
  result_.cost = J;
  gradient_norm_ = relative_gradient_ = std::numeric_limits<Scalar>::quiet_NaN();
  if (!std::isfinite(J)) return finish(IlqrStatus::NonFinite);

  Scalar mu = st.reg_init, dmu = 1;
  bool small_step = false;  // the last accepted full step changed J by <= cost_tolerance * J
  for (int iter = 0;; ++iter) {
    if (observer_) observer_(iter, J);
    IlqrIteration info;
    info.iteration = iter;
    auto t0 = clock::now();
    if (!derivatives_current_) linearize();  // else the accepted rollout computed them
    info.derivatives_s = detail::seconds_since(t0);
    if (!allFinite_AB()) return finish(IlqrStatus::NonFinite);
    // Backward pass, raising mu until every Q_uu is positive definite.
    t0 = clock::now();
    bool ok = false;
    if (st.mode == IlqrMode::Paper) {
      ok = backward_paper();
      if (!ok) {
        info.backward_s = detail::seconds_since(t0);
        result_.trace.push_back(info);
        return finish(IlqrStatus::NonFinite);
      }
    } else {
      for (;;) {
        // Ddp: full second order where its Q_uu is positive definite at this mu; where it is
        // not (far from the optimum the f_xx terms dominate dt R), this iteration falls back to
        // the Gauss-Newton pass instead of inflating mu.
        info.second_order = st.mode == IlqrMode::Ddp;
        ok = info.second_order && backward_ilqr(true, mu);
        if (!ok) {
          info.second_order = false;
          ok = backward_ilqr(false, mu);
        }
        if (ok) break;
        increase_mu(mu, dmu);
        if (mu > st.reg_max) break;
      }
    }
    if (!ok) adjoint_gradient();  // else the completed backward pass computed it
    info.backward_s = detail::seconds_since(t0);
    info.regularization = mu;
    info.gradient_norm = gradient_norm_;
    info.relative_gradient = relative_gradient_;
    info.cost = J;
    if (!ok) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::LineSearchFailed);
    }
    const Scalar expected_full = st.mode == IlqrMode::Paper ? Scalar(0) : -(dV1_ + dV2_);
    // J sums N + 1 terms, each with a few eps of relative round-off: a predicted reduction below
    // sqrt(N + 1) eps J cannot be told from noise by comparing costs, so it counts as converged
    // (without this floor the line search shrinks alpha on noise; seen with cost_tolerance 1e-15).
    const Scalar noise = std::numeric_limits<Scalar>::epsilon() * std::sqrt(Scalar(N_ + 1)) * std::abs(J);
    const bool tiny_model_step = st.mode != IlqrMode::Paper && expected_full <= std::max(st.cost_tolerance * J, noise);
    if (relative_gradient_ <= st.gradient_tolerance || small_step || tiny_model_step) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::Converged);
    }
    if (iter >= st.max_iterations) {
      result_.trace.push_back(info);
      return finish(IlqrStatus::IterationLimit);
    }
    // Forward pass.
    t0 = clock::now();
    Scalar J_new = 0;
    bool accepted = false, at_round_off = false;
    if (st.mode == IlqrMode::Paper) {
      J_new = forward_paper(x0);
      info.line_search_trials = 1;
      info.step = 1;
      info.expected_change = expected_;
      if (!std::isfinite(J_new)) {
        info.forward_s = detail::seconds_since(t0);
        result_.trace.push_back(info);
        return finish(IlqrStatus::NonFinite);
      }
      accepted = true;
    } else {
      Scalar alpha = 1;
      for (int ls = 0; ls < st.max_line_search; ++ls, alpha *= st.line_search_factor) {
        J_new = rollout_feedback(x0, alpha);
        info.line_search_trials = ls + 1;
        const Scalar expected = -(alpha * dV1_ + alpha * alpha * dV2_);
        const Scalar actual = J - J_new;
        if (std::isfinite(J_new) && actual >= 0 && actual >= st.armijo * expected) {
          accepted = true;
          info.step = alpha;
          info.expected_change = expected;
          break;
        }
        if (std::isfinite(J_new) && expected <= noise) {  // shorter steps only predict less: stop
          at_round_off = true;
          break;
        }
      }
    }
    info.forward_s = detail::seconds_since(t0);
    if (accepted) {
      const Scalar change = J - J_new;
      std::swap(result_.x, x_new_);
      std::swap(result_.u, u_new_);
      derivatives_current_ = true;  // the rollout's A_k, B_k are the new nominal's
      small_step = info.step == 1 && std::abs(change) <= st.cost_tolerance * std::abs(J_new);
      J = J_new;
      ++result_.iterations;
      info.cost = J;
      info.cost_change = change;
      if (st.mode != IlqrMode::Paper) decrease_mu(mu, dmu);
      result_.cost_history.push_back(J);
      result_.cost = J;
      result_.trace.push_back(info);
    } else if (at_round_off) {  // no verifiable decrease left: the nominal is the optimum
      result_.trace.push_back(info);
      return finish(IlqrStatus::Converged);
    } else {
      result_.trace.push_back(info);
      increase_mu(mu, dmu);
      if (mu > st.reg_max) return finish(IlqrStatus::LineSearchFailed);
    }
  }
}

template <class Model>
auto IlqrSolver<Model>::finish(IlqrStatus s) -> const Result& {
  result_.status = s;
  result_.gradient_norm = gradient_norm_;
  result_.relative_gradient = relative_gradient_;
  return result_;
}

//! The finger's iLQR: explicit-Euler chain dynamics (eq. 8) with N joints (fixed or Dynamic).
template <int N>
using Ilqr = IlqrSolver<EulerChainModel<N>>;

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_ILQR_INSTANTIATIONS(EXTERN, N) EXTERN template class IlqrSolver<EulerChainModel<N>>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_ILQR_INSTANTIATIONS(extern, 3)
FINGER_LQ_ILQR_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
