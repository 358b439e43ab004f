#pragma once
// The dense least-squares oracle of Theorem 2 and the realisation's identities, shared by the contact design's
// tests (test_constrained_lq.cpp) and the lagged design's (test_actuator.cpp). Generic over the design type: it
// reads only linearisation.{A, B, C, D, x0, u0, lambda0}, settings.{Q, Qf, P, R, x_star, x_ref, lambda_ref,
// u_ref, horizon}, realisation and control() / predicted_lambda(). The numerics are compiled once
// (dense_lq_oracle.cpp); the templates here only copy a design into the views below.
#include <doctest/doctest.h>

#include <functional>
#include <type_traits>
#include <vector>

#include "finger_lq/fwd.hpp"
#include "test_utils.hpp"

namespace finger_lq::test {

// ---------------------------------------------------------------------------------------------------------
// The oracle: the same finite-horizon problem as ONE dense least-squares problem in the full coordinates.
// Written independently of the library's realisation: no SVD, no V2/W2, no Riccati. The multiplier is
// eliminated with the DAE's own condition (the constraint holds two steps ahead, D delta x_{k+2} = 0, which
// for a mechanical system is D A delta x_{k+1} = 0 since D B = D C = 0), the states by forward substitution,
// and the stacked controls U solve min 1/2 || M U + r0 ||^2 by Householder QR (never M^T M).
struct DenseProblem {
  MatX A, B, C, D;       // full linearisation (eqs. 19-20)
  VecX x0, u0, lambda0;  // equilibrium
  MatX Q, Qf, P, R;
  VecX x_star, x_ref, lambda_ref, u_ref;
  //! Extra weight on the multiplier of the last step, 1/2 (lambda_{N-1} - lambda_ref)^T P_last (..) (m x m);
  //! empty: none. The lagged design's terminal force term (LaggedTerminalWeights::force).
  MatX P_last;
  int N = 0;
};
struct DenseSolution {
  std::vector<VecX> u, x, lambda;  // u_k, lambda_k (k < N), x_k (k <= N), full quantities
  double cost = 0;
};

//! Square root L with X = L^T L of a symmetric PSD matrix (eigen-decomposition, negatives clamped).
MatX psd_sqrt(const MatX& X);
//! The problem's cost of a full trajectory (x_0..x_N, lambda_k, u_k).
double full_cost(const DenseProblem& p, const std::vector<VecX>& x, const std::vector<VecX>& l,
                 const std::vector<VecX>& u);
//! Rolls the full linear DAE forward under the controls u: lambda_k from D A delta x_{k+1} = 0.
void rollout(const DenseProblem& p, const VecX& x_init, const std::vector<VecX>& u, std::vector<VecX>& x,
             std::vector<VecX>& l);
//! The dense least-squares optimum from x_init.
DenseSolution solve_dense(const DenseProblem& p, const VecX& x_init);
//! A state on the linear constraint manifold {D dx = 0, D A dx = 0}, found without the realisation:
//! the component of a random vector orthogonal to the rows of [D; D A] (least squares by QR).
VecX state_on_manifold(const DenseProblem& p, double scale);
double max_abs(const std::vector<VecX>& v);
double max_diff(const std::vector<VecX>& a, const std::vector<VecX>& b);

//! A design's law u_k(x_k) and its eq. 22 multiplier lambda(x_k, u_k), in full coordinates.
using ControlLaw = std::function<VecX(const VecX& x, int k)>;
using MultiplierPrediction = std::function<VecX(const VecX& x, const VecX& u)>;
template <class Design>
ControlLaw control_law(const Design& d) {
  return [&d](const VecX& x, int k) -> VecX { return d.control(x, k); };
}

//! Theorem 2's law rolled out on the full linear DAE from x_init.
DenseSolution theorem2_rollout(const ControlLaw& control, const DenseProblem& p, const VecX& x_init);
template <class Design>
DenseSolution theorem2_rollout(const Design& d, const DenseProblem& p, const VecX& x_init) {
  return theorem2_rollout(control_law(d), p, x_init);
}

//! What check_identities reads of a design, as run-time-sized matrices.
struct LinearisationView {
  MatX A, C, D;
};
struct RealisationView {
  MatX V2, Gamma, W2, T, Tinv, Abar;
  double T_condition = 0, T_equilibrated_condition = 0;
  Eigen::Index reduced_dim = 0;
};
//! The realisation's identities (21)-(22) to round-off, and Abar's eigenvalues among the full dynamics'.
void check_identities(const LinearisationView& lin, const RealisationView& re);
template <class Design>
void check_identities(const Design& d) {
  const auto& lin = d.linearisation;
  const auto& re = d.realisation;
  check_identities(LinearisationView{lin.A, lin.C, lin.D},
                   RealisationView{re.V2, re.Gamma, re.W2, re.T, re.Tinv, re.Abar, re.T_condition,
                                   re.T_equilibrated_condition, re.reduced_dim});
}

//! The design's extra weight on lambda_{N-1} (LaggedConstrainedLqDesign::P_last), empty for a design without one.
template <class Design, class = void>
struct HasLastForceWeight : std::false_type {};
template <class Design>
struct HasLastForceWeight<Design, std::void_t<decltype(std::declval<const Design&>().P_last)>> : std::true_type {};

//! The dense problem of a design: its linearisation (A, B, C, D, x0, u0, lambda0) and its weights, in full coordinates
//! (ConstrainedLqDesign, and LaggedConstrainedLqDesign with z = (x, tau)).
template <class Design>
DenseProblem dense_problem(const Design& d) {
  DenseProblem p;
  const auto& lin = d.linearisation;
  const auto& s = d.settings;
  p.A = lin.A;
  p.B = lin.B;
  p.C = lin.C;
  p.D = lin.D;
  p.x0 = lin.x0;
  p.u0 = lin.u0;
  p.lambda0 = lin.lambda0;
  p.Q = s.Q;
  p.Qf = s.Qf;
  p.P = s.P;
  p.R = s.R;
  const Eigen::Index ns = p.x0.size(), m = p.lambda0.size(), n = p.u0.size();
  p.x_star = s.x_star.size() ? s.x_star : p.x0;
  p.x_ref = s.x_ref.size() ? s.x_ref : VecX::Zero(ns);
  p.lambda_ref = s.lambda_ref.size() ? s.lambda_ref : VecX::Zero(m);
  p.u_ref = s.u_ref.size() ? s.u_ref : VecX::Zero(n);
  p.N = s.horizon;
  if constexpr (HasLastForceWeight<Design>::value) {
    if (d.P_last.size() && d.P_last.cwiseAbs().maxCoeff() > 0) p.P_last = d.P_last;
  }
  return p;
}

//! The dense optimum and Theorem 2's rollout from the same state on the manifold.
struct DenseComparison {
  DenseProblem problem;
  DenseSolution dense, theorem2;
};

//! Theorem 2 (rolled out on the full linear DAE) against the dense least-squares optimum: costs, controls,
//! multipliers, states and the multiplier eq. 22 predicts. Returns both solutions for further checks.
DenseComparison check_theorem2_against_dense(const DenseProblem& p, const ControlLaw& control,
                                             const MultiplierPrediction& predicted_lambda, double control_tol,
                                             double x_scale);
template <class Design>
DenseComparison check_theorem2_against_dense(const Design& d, double control_tol, double x_scale) {
  return check_theorem2_against_dense(
      dense_problem(d), control_law(d),
      [&d](const VecX& x, const VecX& u) -> VecX { return d.predicted_lambda(x, u); }, control_tol, x_scale);
}

}  // namespace finger_lq::test
