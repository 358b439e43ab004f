// Actuator lag (issue 18): ActuatorParams' validation, LaggedChainModel's Jacobians and second derivatives
// against central differences, the lagged contact linearisation against differences of the nonlinear augmented
// DAE, its relative degrees (sigma = 2, r = 3), the realisation's identities and Theorem 2 on the lagged finger
// against the dense least-squares optimum (support/dense_lq_oracle.hpp, the oracle of test_constrained_lq.cpp).
#include <algorithm>
#include <cmath>
#include <string>

#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_model.hpp"
#include "finger_lq/model/actuator.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/numdiff.hpp"
#include "finger_lq/sim/delayed_policy.hpp"
#include "finger_lq/sim/lagged_policy.hpp"
#include "support/allocation_counter.hpp"
#include "support/dense_lq_oracle.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {

const double kDeg = M_PI / 180.0;

//! The paper's equilibrium exactly on the surface (as test_constrained_lq.cpp writes it).
Vec<3> paper_theta0() { return Vec<3>(60 * kDeg, 30 * kDeg, std::acos(-0.6) - M_PI / 2); }

template <class Fn>
std::string invalid_argument_field(Fn&& fn) {
  try {
    fn();
  } catch (const InvalidArgument& e) {
    return e.field();
  }
  return "(nothing thrown)";
}

//! The paper's finger on its surface with the weights of eq. 54, through a lag of time constant T.
LaggedConstrainedLqDesign<3, 1> lagged_paper_design(double T, double lambda_ref = -1, int horizon = 100,
                                                    const LaggedTerminalWeights& terminal = {}) {
  auto s = ConstrainedLqSettings::paper(3, 1, 1e-3, horizon);
  if (lambda_ref >= 0) s.lambda_ref = VecX::Constant(1, lambda_ref);
  return design_lagged_constrained_lq(Chain<3>(ChainParams::paper()), Constraint<1>::paper_surface(), paper_theta0(),
                                      Vec<1>(0.1), ActuatorParams::lag(T), s, terminal);
}

//! A 4-link chain (run-time sizes) against a tilted line, with a state cost and references, through a lag.
LaggedConstrainedLqDesign<Dynamic, Dynamic> lagged_chain4_design(double T, int horizon = 80,
                                                                 const LaggedTerminalWeights& terminal = {}) {
  const Chain<Dynamic> chain(ChainParams::uniform(4));
  VecX theta0(4);
  theta0 << 50 * kDeg, 30 * kDeg, 20 * kDeg, 25 * kDeg;
  const Vec2 normal(1, 0.3);
  const auto line = Constraint<Dynamic>::line(normal, normal.dot(chain.fingertip(theta0)));
  ConstrainedLqSettings s;
  s.linearisation.dt = 2e-3;
  s.horizon = horizon;
  s.Q = MatX::Identity(8, 8);
  s.Q.bottomRightCorner(4, 4) *= 0.1;
  s.Qf = 10 * MatX::Identity(8, 8);
  s.P = 2e-3 * MatX::Identity(1, 1);
  s.R = 1e-5 * MatX::Identity(4, 4);
  VecX x0(8);
  x0 << theta0, VecX::Zero(4);
  s.x_star = x0 + 0.02 * random_vector(8, -1, 1);
  s.x_ref = x0 + 0.01 * random_vector(8, -1, 1);
  s.lambda_ref = VecX::Constant(1, 0.25);
  s.u_ref = 0.01 * random_vector(4, -1, 1);
  return design_lagged_constrained_lq(chain, line, theta0, VecX::Constant(1, 0.2), ActuatorParams::lag(T), s,
                                      terminal);
}

}  // namespace

TEST_CASE("ActuatorParamsRejectBadValuesNamingTheField") {
  ActuatorParams a;
  CHECK_NOTHROW(a.validate());  // the paper's direct torque
  a.time_constant = -1e-3;
  CHECK(invalid_argument_field([&] { a.validate(); }) == "time_constant");
  a.time_constant = std::nan("");
  CHECK(invalid_argument_field([&] { a.validate(); }) == "time_constant");
  a.time_constant = 0.04;
  a.delay_steps = -1;
  CHECK(invalid_argument_field([&] { a.validate(); }) == "delay_steps");
  // The augmented model refuses T = 0 (the paper's model has no torque state) and a delay (not modelled).
  const Chain<3> chain(ChainParams::paper());
  CHECK(invalid_argument_field([&] { LaggedChainModel<3>(chain, ActuatorParams::direct()); }) == "time_constant");
  ActuatorParams delayed = ActuatorParams::lag(0.04);
  delayed.delay_steps = 2;
  CHECK(invalid_argument_field([&] { LaggedChainModel<3>(chain, delayed); }) == "delay_steps");
  auto s = ConstrainedLqSettings::paper();
  const auto surface = Constraint<1>::paper_surface();
  CHECK(invalid_argument_field([&] {
          design_lagged_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), ActuatorParams::direct(), s);
        }) == "time_constant");
  // dt = 1 ms >= 2T: explicit Euler of the lag diverges.
  CHECK(invalid_argument_field([&] {
          design_lagged_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), ActuatorParams::lag(4e-4), s);
        }) == "time_constant");
  s.Q = MatX::Zero(9, 9);  // the chain's weights are 2n x 2n; the design pads them itself
  CHECK(invalid_argument_field([&] {
          design_lagged_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), ActuatorParams::lag(0.04), s);
        }) == "Q");
}

TEST_CASE("LaggedModelJacobiansMatchCentralDifferences") {
  const double dt = 1e-3;
  auto check = [&](const auto& model, int n) {
    using Model = std::decay_t<decltype(model)>;
    for (int trial = 0; trial < 5; ++trial) {
      typename Model::VecS z = random_vector(3 * n, -2, 2);
      z.tail(n) = random_vector(n, -0.05, 0.05);  // torques of the finger's size [N m]
      const typename Model::VecU u = random_vector(n, -0.05, 0.05);
      typename Model::VecS zn;
      typename Model::MatSS A;
      typename Model::MatSU B;
      model.step(z, u, dt, zn, &A, &B);
      const MatX A_fd = central_difference(
          [&](const typename Model::VecS& zz) {
            typename Model::VecS out;
            model.step(zz, u, dt, out);
            return out;
          },
          z, 3 * n);
      const MatX B_fd = central_difference(
          [&](const typename Model::VecU& uu) {
            typename Model::VecS out;
            model.step(z, uu, dt, out);
            return out;
          },
          u, 3 * n);
      INFO("n = " << n << " rel err A " << rel_err(A, A_fd) << ", B " << rel_err(B, B_fd));
      CHECK(close_rel(A, A_fd, kCentralDiff));  // see kCentralDiff (h = cbrt(eps))
      // B = dt/T [0; 0; I] is constant, and differences of an affine map are exact up to round-off of
      // (z + h) - (z - h) over 2h: eps / h ~ 4e-11 relative.
      CHECK(close_rel(B, B_fd, 1e-9));
      CHECK(MatX(A) != A_fd);  // not bit-identical: the analytic path is really analytic
    }
  };
  check(LaggedChainModel<3>(Chain<3>(ChainParams::paper()), ActuatorParams::lag(0.04)), 3);
  check(LaggedChainModel<Dynamic>(Chain<Dynamic>(ChainParams::uniform(5)), ActuatorParams::lag(0.01)), 5);
}

TEST_CASE("LaggedModelSecondOrderMatchesDifferencesOfItsJacobians") {
  const double dt = 1e-3;
  auto check = [&](const auto& model, int n) {
    using Model = std::decay_t<decltype(model)>;
    typename Model::VecS z = random_vector(3 * n, -2, 2);
    z.tail(n) = random_vector(n, -0.05, 0.05);
    const typename Model::VecU u = random_vector(n, -0.05, 0.05);
    const typename Model::VecS p = random_vector(3 * n, -1, 1);
    typename Model::MatSS H, H_fd;
    typename Model::MatUS G, G_fd;
    model.second_order(z, u, dt, p, H, G);
    detail::second_order_by_differences(model, z, u, dt, p, H_fd, G_fd);
    INFO("n = " << n << " rel err Hzz " << rel_err(H, H_fd));
    CHECK(close_rel(H, H_fd, kCentralDiff));  // differences of the analytic A (tested above), h = cbrt(eps)
    // The command enters only the linear lag row: the mixed block is exactly zero, and so are its differences
    // (B does not depend on z at all).
    CHECK(MatX(G).cwiseAbs().maxCoeff() == 0.0);
    CHECK(MatX(G_fd).cwiseAbs().maxCoeff() == 0.0);
    // thetaddot is affine in tau: no tau-tau curvature.
    CHECK(MatX(H.bottomRightCorner(n, n)).cwiseAbs().maxCoeff() == 0.0);
  };
  check(LaggedChainModel<3>(Chain<3>(ChainParams::paper()), ActuatorParams::lag(0.04)), 3);
  check(LaggedChainModel<Dynamic>(Chain<Dynamic>(ChainParams::uniform(5)), ActuatorParams::lag(0.01)), 5);
}

TEST_CASE("LaggedModelMovesTheChainAsEulerChainModelDrivenByTau") {
  // The (theta, thetadot) part of a lagged step is the chain's Euler step with the torque state as its input,
  // bit for bit (the same free_dynamics call), and fixed and run-time sizes agree.
  const Chain<3> chain(ChainParams::paper());
  const LaggedChainModel<3> lagged(chain, ActuatorParams::lag(0.04));
  const EulerChainModel<3> plain(chain);
  const LaggedChainModel<Dynamic> dyn(Chain<Dynamic>(ChainParams::paper()), ActuatorParams::lag(0.04));
  const double dt = 1e-3;
  for (int trial = 0; trial < 3; ++trial) {
    Vec<9> z = random_vector(9, -1, 1);
    z.tail(3) = random_vector(3, -0.05, 0.05);
    const Vec<3> u = random_vector(3, -0.05, 0.05);
    Vec<9> zn;
    Mat<9, 9> A;
    Mat<9, 3> B;
    lagged.step(z, u, dt, zn, &A, &B);
    Vec<6> xn;
    Mat<6, 6> Ax;
    Mat<6, 3> Bx;
    plain.step(z.head<6>(), z.tail<3>(), dt, xn, &Ax, &Bx);
    CHECK(zn.head<6>() == xn);
    CHECK(A.topLeftCorner<6, 6>() == Ax);
    CHECK(A.topRightCorner<6, 3>() == Bx);
    // The lag row: tau' = tau + dt/T (u - tau), to round-off of the two groupings.
    CHECK(close_rel(zn.tail<3>(), (z.tail<3>() + dt / 0.04 * (u - z.tail<3>())).eval(), kRoundOff));
    VecX znd;
    MatX Ad, Bd;
    dyn.step(VecX(z), VecX(u), dt, znd, &Ad, &Bd);
    CHECK(close_rel(znd, zn, kRoundOff));  // fixed vs run-time size: the same arithmetic, round-off only
    CHECK(close_rel(Ad, A, kRoundOff));
    CHECK(close_rel(Bd, B, kRoundOff));
  }
}

TEST_CASE("LaggedLinearisationMatchesDifferencesOfTheNonlinearDae") {
  // A_z, B_z, C_z of the augmented Euler step z + dt (F(x, tau, lambda), (u - tau) / T) and D_z = dt dPhi/dz,
  // against central differences of those nonlinear maps at the equilibrium.
  const Chain<3> chain(ChainParams::paper());
  const auto surface = Constraint<1>::paper_surface();
  const double T = 0.04;
  LinearisationSettings ls;
  const auto lin = linearise_lagged_dae(chain, surface, paper_theta0(), Vec<1>(0.1), ActuatorParams::lag(T), ls);
  const double dt = lin.dt;
  auto f = [&](const Vec<9>& z, const Vec<3>& u, const Vec<1>& l) {
    Vec<9> out;
    out.head<6>() = z.head<6>() + dt * constrained_dynamics(chain, surface, z.head<6>().eval(), z.tail<3>().eval(), l);
    out.tail<3>() = z.tail<3>() + dt / T * (u - z.tail<3>());
    return out;
  };
  const Vec<9> z0 = lin.x0;
  const Vec<3> u0 = lin.u0;
  const Vec<1> l0 = lin.lambda0;
  const MatX A_fd = central_difference([&](const Vec<9>& z) { return f(z, u0, l0); }, z0, 9);
  const MatX B_fd = central_difference([&](const Vec<3>& u) { return f(z0, u, l0); }, u0, 9);
  const MatX C_fd = central_difference([&](const Vec<1>& l) { return f(z0, u0, l); }, l0, 9);
  const MatX D_fd = central_difference(
      [&](const Vec<9>& z) { return (dt * surface.value(chain.fingertip(z.head<3>().eval()))).eval(); }, z0, 1);
  INFO("rel err A " << rel_err(lin.A, A_fd) << ", B " << rel_err(lin.B, B_fd) << ", C " << rel_err(lin.C, C_fd)
                    << ", D " << rel_err(lin.D, D_fd));
  CHECK(close_rel(lin.A, A_fd, kCentralDiff));  // h = cbrt(eps): see kCentralDiff
  CHECK(close_rel(lin.B, B_fd, kCentralDiff));
  CHECK(close_rel(lin.C, C_fd, kCentralDiff));
  CHECK(close_rel(lin.D, D_fd, kCentralDiff));
  // The equilibrium holds: the command equals the torque state, which is linearise_dae's u0, and the
  // augmented dynamics are at rest there (F(x0, tau0, lambda0) = 0 to round-off of the static balance).
  CHECK(lin.x0.tail<3>() == lin.base.u0);
  const Vec<9> rest = f(z0, u0, l0) - z0;
  // dt times M^-1 (~1e5 for 0.05 kg links) times the O(1e-17 N m) round-off of the balance: ~1e-15; 1e-12 is
  // still far below the 1e-6 that an error of 1 uN m in tau0 would leave.
  CHECK(rest.cwiseAbs().maxCoeff() <= 1e-12);
}

TEST_CASE("LaggedContactHasSigmaTwoAndRThree") {
  for (double T : {0.01, 0.04}) {
    INFO("T = " << T);
    const auto d = lagged_paper_design(T, -1, 10);
    const auto& re = d.realisation;
    const auto& lin = d.linearisation;
    // The multiplier still reaches the constraint's second difference, the command only through the lag.
    REQUIRE(re.degrees.sigma.size() == 1);
    CHECK(re.degrees.sigma[0] == 2);
    CHECK(re.degrees.r[0] == 3);
    CHECK(re.reduced_dim == 9 - 2);
    CHECK(re.Gamma.rows() == 2);
    // Structurally zero (docs/actuator_lag.md): D B, D C, D A B, hence L = D A B and Ebar = -G^-1 L.
    CHECK((lin.D * lin.B).norm() == 0.0);
    CHECK((lin.D * lin.C).norm() == 0.0);
    CHECK((lin.D * lin.A * lin.B).norm() == 0.0);
    CHECK(re.L.norm() == 0.0);
    CHECK(re.Ebar.norm() == 0.0);
    // The products that do not vanish are the chain's, scaled: D_z A_z C_z = (D A C)_chain and
    // D_z A_z^2 B_z = (dt/T) (D A B)_chain (the lag's dt/T in front of the chain's torque path). Round-off of
    // differently grouped products of O(1)-relative terms: kRoundOff.
    const auto& b = lin.base;
    const MatX G_chain = b.D * b.A * b.C, L_chain = b.D * b.A * b.B;
    CHECK(close_rel(re.G, G_chain, kRoundOff));
    CHECK(close_rel(MatX(lin.D * lin.A * lin.A * lin.B), MatX(lin.dt / T * L_chain), kRoundOff));
    // The multiplier's dependence on the torque state is the chain's Ebar: H's tau block is (D A B)_chain.
    CHECK(close_rel(MatX(re.H.rightCols(3)), L_chain, kRoundOff));
    MESSAGE("T = " << T << ": sigma = " << re.degrees.sigma[0] << ", r = " << re.degrees.r[0] << ", cond(T) "
                   << re.T_condition << ", cond(T equilibrated) " << re.T_equilibrated_condition
                   << ", Gamma s_min/s_max " << re.singular_values.minCoeff() / re.singular_values.maxCoeff());
  }
  // A 4-link chain with run-time sizes: the same degrees.
  const auto d4 = lagged_chain4_design(0.02, 10);
  CHECK(d4.realisation.degrees.sigma == std::vector<int>{2});
  CHECK(d4.realisation.degrees.r == std::vector<int>{3});
  CHECK(d4.realisation.reduced_dim == 12 - 2);
}

TEST_CASE("LaggedRealisationIdentitiesHoldToRoundOff") {
  SUBCASE("paper finger, T = 10 ms") { check_identities(lagged_paper_design(0.01, -1, 10)); }
  SUBCASE("paper finger, T = 40 ms") { check_identities(lagged_paper_design(0.04, -1, 10)); }
  SUBCASE("4-link chain, T = 20 ms") { check_identities(lagged_chain4_design(0.02, 10)); }
}

namespace {
//! Theorem 2 against the dense optimum, then the real-time controller on the same rollout (as test_constrained_lq).
template <int N, int M>
void check_lagged_against_dense(const LaggedConstrainedLqDesign<N, M>& d, double control_tol, double x_scale) {
  const DenseComparison cmp = check_theorem2_against_dense(d, control_tol, x_scale);
  const double umax = max_abs(cmp.dense.u);
  const LaggedConstrainedLqController<N, M> ctl(d);
  double dctl = 0, dlam = 0;
  for (int k = 0; k < cmp.problem.N; ++k) {
    const Vec<lagged_state_dim(N)> z = cmp.theorem2.x[k];
    const Vec<N> u = cmp.theorem2.u[k];
    dctl = std::max(dctl, (VecX(ctl.compute(z, k)) - cmp.theorem2.u[k]).cwiseAbs().maxCoeff());
    dlam =
        std::max(dlam, (VecX(ctl.predicted_lambda(z, u)) - d.predicted_lambda(VecX(z), VecX(u))).cwiseAbs().maxCoeff());
  }
  CHECK(dctl <= 1e-12 * umax);  // the same arithmetic regrouped: round-off only
  CHECK(dlam <= 1e-12 * std::max(max_abs(cmp.dense.lambda), 1e-3));
}
}  // namespace

TEST_CASE("Theorem2EqualsDenseQpForTheLaggedFinger") {
  // The bounds of Theorem2EqualsDenseQpForThePaperWeights (test_constrained_lq.cpp): costs to 1e-9 relative
  // (the bound), controls, multipliers and states to 1e-5 of their scale with the paper's weights
  // (S_0 / S_N ~ 1e-7 and an ill-conditioned T cost digits in the comparison, not in the law). With a state
  // cost the chain alone agrees to 1e-9; through the lag the controls agree to ~1.5e-9 (the command reaches the
  // state one step later, through dt/T, and the dense least-squares matrix loses that digit), so 1e-8: still
  // five orders below the O(1e-3 .. 1) of a wrong gain.
  SUBCASE("T = 10 ms, printed cost") { check_lagged_against_dense(lagged_paper_design(0.01), 1e-5, 1e-2); }
  SUBCASE("T = 40 ms, printed cost") { check_lagged_against_dense(lagged_paper_design(0.04), 1e-5, 1e-2); }
  SUBCASE("T = 40 ms, lambda_ref = 0.1") { check_lagged_against_dense(lagged_paper_design(0.04, 0.1), 1e-5, 1e-2); }
  SUBCASE("4-link chain with a state cost, T = 20 ms") {
    check_lagged_against_dense(lagged_chain4_design(0.02), 1e-8, 1e-2);
  }
  // The terminal terms of LaggedTerminalWeights (docs/actuator_lag.md, "Rest at t_final"): the oracle carries
  // them independently (Qf's torque block through settings.Qf, the last step's force as one more least-squares
  // block from its own multiplier elimination), so the same bounds test the stitched sweep. at_rest() is the
  // task's; 10 and 1e3 are far from the unit weights, the second well above the posture weight Qf = I.
  SUBCASE("T = 40 ms, lambda_ref = 0.1, at rest at t_final") {
    check_lagged_against_dense(lagged_paper_design(0.04, 0.1, 100, LaggedTerminalWeights::at_rest()), 1e-5, 1e-2);
  }
  SUBCASE("T = 40 ms, lambda_ref = 0.1, heavy terminal terms") {
    check_lagged_against_dense(lagged_paper_design(0.04, 0.1, 100, LaggedTerminalWeights{10, 1e3}), 1e-5, 1e-2);
  }
  SUBCASE("4-link chain with a state cost, T = 20 ms, at rest at t_final") {
    check_lagged_against_dense(lagged_chain4_design(0.02, 80, LaggedTerminalWeights::at_rest()), 1e-8, 1e-2);
  }
}

TEST_CASE("LaggedTerminalTermsReachTheProblem") {
  // none() is eq. 18 as before, bit for bit; the weights land in Qf's torque block and in P_last; a horizon of
  // one step is the last step alone; bad weights name their field.
  const auto d0 = lagged_paper_design(0.04, 0.1, 20);
  const auto dn = lagged_paper_design(0.04, 0.1, 20, LaggedTerminalWeights::none());
  CHECK(d0.riccati.Kx.front() == dn.riccati.Kx.front());
  CHECK(d0.riccati.feedforward.back() == dn.riccati.feedforward.back());
  CHECK(d0.P_last.cwiseAbs().maxCoeff() == 0.0);
  const auto dr = lagged_paper_design(0.04, 0.1, 20, LaggedTerminalWeights{2, 3});
  CHECK(dr.settings.Qf.bottomRightCorner(3, 3) == 2 * MatX::Identity(3, 3));
  CHECK(dr.settings.Qf.topLeftCorner(6, 6) == d0.settings.Qf.topLeftCorner(6, 6));
  CHECK(dr.P_last == 3 * MatX::Identity(1, 1));
  CHECK(dr.horizon() == 20);
  CHECK(dr.riccati.S.size() == 21);
  CHECK(dr.riccati.v.size() == 21);
  CHECK(dr.riccati.c.size() == 21);
  // The steps before the last see the last step's value function as their terminal one; so S_N is Qbar_f as ever.
  CHECK(dr.riccati.S.back() == dr.cost.Qbar_f);
  const auto d1 = lagged_paper_design(0.04, 0.1, 1, LaggedTerminalWeights::at_rest());
  CHECK(d1.horizon() == 1);
  check_lagged_against_dense(d1, 1e-5, 1e-2);
  auto s = ConstrainedLqSettings::paper(3, 1, 1e-3, 5);
  const Chain<3> chain(ChainParams::paper());
  const auto surface = Constraint<1>::paper_surface();
  const auto field = [&](LaggedTerminalWeights w) {
    return invalid_argument_field([&] {
      design_lagged_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), ActuatorParams::lag(0.04), s, w);
    });
  };
  CHECK(field(LaggedTerminalWeights{-1, 0}) == "terminal.torque");
  CHECK(field(LaggedTerminalWeights{0, std::nan("")}) == "terminal.force");
}

TEST_CASE("LaggedPredictedCostIsTheOptimalCost") {
  // V_0(zbar) = 1/2 zbar^T S_0 zbar + v_0^T zbar + c_0 equals the dense optimum (as PredictedCostIsTheOptimalCost).
  const auto d = lagged_chain4_design(0.02);
  const DenseProblem p = dense_problem(d);
  const VecX z_init = state_on_manifold(p, 1e-2);
  const double optimum = solve_dense(p, z_init).cost;
  INFO("predicted " << d.predicted_cost(z_init) << ", dense " << optimum);
  CHECK(std::abs(d.predicted_cost(z_init) - optimum) <= 1e-9 * optimum);  // Q > 0: well conditioned
  // With the terminal terms: the stitched sweep's c_0 carries the last step's force constant.
  const auto dr = lagged_chain4_design(0.02, 80, LaggedTerminalWeights::at_rest());
  const DenseProblem pr = dense_problem(dr);
  const double opt_r = solve_dense(pr, z_init).cost;
  INFO("at rest: predicted " << dr.predicted_cost(z_init) << ", dense " << opt_r);
  CHECK(std::abs(dr.predicted_cost(z_init) - opt_r) <= 1e-9 * opt_r);
}

TEST_CASE("LaggedDesignOptionsReachTheAugmentedProblem") {
  const Chain<3> chain(ChainParams::paper());
  const auto surface = Constraint<1>::paper_surface();
  const ActuatorParams a = ActuatorParams::lag(0.04);
  auto s = ConstrainedLqSettings::paper(3, 1, 1e-3, 20);
  // u_ref_at_equilibrium: the command's deviation from u0 = tau0 is weighted, as with u_ref = u0 given.
  s.u_ref_at_equilibrium = true;
  const auto d1 = design_lagged_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), a, s);
  s.u_ref_at_equilibrium = false;
  s.u_ref = VecX(d1.linearisation.u0);
  const auto d2 = design_lagged_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), a, s);
  CHECK(d1.settings.u_ref == d2.settings.u_ref);
  CHECK(d1.riccati.feedforward.front() == d2.riccati.feedforward.front());  // the same arithmetic
  // The padded weights: the chain's blocks as given, zero on the torque state.
  CHECK(d1.settings.Q.rows() == 9);
  CHECK(d1.settings.Qf.topLeftCorner(6, 6) == s.Qf);
  CHECK(d1.settings.Qf.bottomRightCorner(3, 3).cwiseAbs().maxCoeff() == 0.0);
  // The exact zero-order hold of the reduced continuous model replaces Abar, Bbar (as design_constrained_lq).
  s.discretisation = Discretisation::ZeroOrderHold;
  const auto dz = design_lagged_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), a, s);
  CHECK(dz.realisation.Abar == dz.continuous.exact.A);
  CHECK(dz.realisation.Bbar == dz.continuous.exact.B);
  CHECK(dz.realisation.Abar.rows() == 7);
}

TEST_CASE("LaggedControllerAfterTheHorizonAndWithoutAllocation") {
  const auto d = lagged_paper_design(0.04, 0.1, 20);
  const LaggedConstrainedLqController<3, 1> ctl(d);
  REQUIRE(d.steady_state.status == SteadyStateStatus::Converged);
  CHECK(ctl.uses_steady_state());
  Vec<9> z = ctl.x0();
  z[0] += 1e-3;
  z[8] += 1e-3;
  // k < 0 is step 0; k >= N is the steady-state law u0 - Kx V2^T (z - z0) - feedforward.
  CHECK(ctl.compute(z, -3) == ctl.compute(z, 0));
  const VecX u_ss =
      VecX(d.linearisation.u0) - d.steady_state.Kx * d.reduced_state(VecX(z)) - d.steady_state.feedforward;
  CHECK(close_rel(VecX(ctl.compute(z, 500)), u_ss, kRoundOff));  // regrouped arithmetic
  // The real-time path makes no heap allocation (fixed n = 3, m = 1).
  Vec<3> acc = Vec<3>::Zero();
  const AllocationWindow window;
  for (int k = 0; k < 40; ++k) {
    const Vec<3> u = ctl.compute(z, k);
    acc += u;
    acc[0] += ctl.predicted_lambda(z, u)[0];
    z[5] += 1e-6;
  }
  CHECK(window.made() == 0);
  CHECK(acc.allFinite());
}

TEST_CASE("LaggedPolicyIsTheExactSampleOfTheLagAndAllocatesNothing") {
  // A constant command u from tau_0: the continuous lag gives tau(t) = u + (tau_0 - u) exp(-t / T), and the
  // wrapper's update is its exact sample, so tau_k = u + (tau_0 - u) exp(-k dt / T) up to the rounding of k
  // multiply-adds (1e-13 of the torque scale 1 N m over 200 steps). The controller sees z = (x, tau_k).
  const Scalar T = 0.04, dt = 1e-3;
  const Vec<3> u(0.3, -0.2, 0.1), tau0(-0.1, 0.05, 0.0);
  Vec<9> seen = Vec<9>::Zero();
  auto p = make_lagged<3>(
      [&](const Vec<9>& z, Scalar, int) {
        seen = z;
        return Command<3>{u, 7};
      },
      T, dt, tau0);
  CHECK(p.gain() == doctest::Approx(1 - std::exp(-dt / T)).epsilon(1e-15));
  const Vec<6> x = (Vec<6>() << 1, 2, 3, 4, 5, 6).finished();
  for (int k = 0; k < 200; ++k) {
    const Vec<3> expected = u + (tau0 - u) * std::exp(-k * dt / T);
    const Command<3> c = p(x, k * dt, k);
    CHECK((c.tau - expected).cwiseAbs().maxCoeff() <= 1e-13);
    CHECK(c.controller == 7);
    CHECK(seen.head<6>() == x);
    CHECK(seen.tail<3>() == c.tau);  // the controller sees the torque applied in this period
  }
  // Composed with the delay (controller -> delay -> lag) and recording the command: no heap allocation per step.
  std::vector<Vec<3>> commands(50, Vec<3>::Zero());
  auto delayed = make_delayed<3>([&](const Vec<9>&, Scalar, int) { return Command<3>{u, 1}; }, 5, tau0, 0);
  auto lagged = make_lagged<3>([&](const Vec<9>& z, Scalar t, int k) { return delayed(z, t, k); }, T, dt, tau0,
                               &commands);
  const long before = allocation_count();
  for (int k = 0; k < 50; ++k) lagged(x, k * dt, k);
  CHECK(allocation_count() - before == 0);
  CHECK(commands[4] == tau0);  // the delay still holds the initial command
  CHECK(commands[5] == u);
  // Bad input names the field.
  const auto any = [](const Vec<9>&, Scalar, int) { return Vec<3>(Vec<3>::Zero()); };
  CHECK_THROWS_WITH_AS(make_lagged<3>(any, 0.0, dt, tau0), doctest::Contains("time_constant must be finite and > 0"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(make_lagged<3>(any, T, -1.0, tau0), doctest::Contains("dt must be finite and > 0"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(make_lagged<3>(any, T, dt, Vec<3>::Constant(std::nan(""))), doctest::Contains("tau_start"),
                       InvalidArgument);
}
