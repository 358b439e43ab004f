// The contact-constrained LQ regulator (Theorem 2): the realisation's identities, the relative degrees,
// Theorem 2 against an independent dense least-squares solve of the same finite-horizon problem, the
// predicted multiplier (eq. 22) against the nonlinear DAE, bad input, and the closed loop on the model.
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <vector>

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/point_contact_design.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/integrators.hpp"
#include "support/contact_designs.hpp"
#include "support/dense_lq_oracle.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {

const double kDeg = M_PI / 180.0;

//! The paper's equilibrium exactly on the surface: theta3 = acos(-0.6) - 90 deg = 36.8699 deg (docs/reference_problem.md).
Vec<3> paper_theta0() { return Vec<3>(60 * kDeg, 30 * kDeg, std::acos(-0.6) - M_PI / 2); }

template <class Fn>
void check_throws_with(Fn&& fn, const char* kind, const std::string& needle) {
  bool thrown = false;
  std::string what;
  try {
    fn();
  } catch (const InvalidArgument& e) {
    thrown = std::string(kind) == "InvalidArgument";
    what = e.what();
  } catch (const NumericalError& e) {
    thrown = std::string(kind) == "NumericalError";
    what = e.what();
  }
  INFO("expected " << kind << " containing '" << needle << "', got '" << what << "'");
  CHECK(thrown);
  CHECK(what.find(needle) != std::string::npos);
}

}  // namespace

TEST_CASE("RealisationIdentitiesHoldToRoundOff") {
  SUBCASE("paper finger") { check_identities(paper_design()); }
  SUBCASE("pinned fingertip") { check_identities(pinned_design(10)); }
  SUBCASE("4-link chain, tilted line") { check_identities(chain4_design(10)); }
}

TEST_CASE("PaperFingerHasSigmaEqualRTwoAndReducedStateFour") {
  const auto d = paper_design(-1, 10);
  const auto& re = d.realisation;
  REQUIRE(re.degrees.sigma.size() == 1);
  CHECK(re.degrees.sigma[0] == 2);
  CHECK(re.degrees.r[0] == 2);
  CHECK(re.reduced_dim == 4);
  CHECK(re.V2.cols() == 4);
  CHECK(re.Abar.rows() == 4);
  // The products Definitions 1-2 test are tiny but not zero: D carries dt (docs/reference_problem.md). An absolute
  // "is zero" test at 1e-6 would call D A B zero and report r = 3; the relative test does not.
  const auto& lin = d.linearisation;
  const double DAB = (lin.D * lin.A * lin.B).norm(), DAC = (lin.D * lin.A * lin.C).norm();
  INFO("||D A B|| = " << DAB << ", ||D A C|| = " << DAC);
  CHECK(DAB < 1e-6);
  CHECK(DAC < 1e-7);
  CHECK((lin.D * lin.B).norm() == 0.0);  // structurally zero: D = dt [J_Phi, 0], B = [0; dt M^-1]
  CHECK((lin.D * lin.C).norm() == 0.0);
  // The pinned fingertip: two constraints of degree 2 leave 2 reduced states; the 4-link chain 6.
  const auto p = pinned_design(10);
  CHECK(p.realisation.degrees.sigma == std::vector<int>{2, 2});
  CHECK(p.realisation.degrees.r == std::vector<int>{2, 2});
  CHECK(p.realisation.reduced_dim == 2);
  CHECK(chain4_design(10).realisation.reduced_dim == 6);
}

TEST_CASE("RelativeDegreesOfASyntheticSystem") {
  // delta x = (a, b): D = [1 0], A = [1 1; 0 1]. C = (0, 1): D C = 0, D A C = 1 -> sigma = 2.
  MatX A(2, 2), C(2, 1), D(1, 2);
  A << 1, 1, 0, 1;
  C << 0, 1;
  D << 1, 0;
  SUBCASE("B = C: r = sigma = 2") {
    const auto rd = relative_degrees(A, C, C, D);
    CHECK(rd.r[0] == 2);
    CHECK(rd.sigma[0] == 2);
  }
  SUBCASE("B reaches the constraint directly: r = 1 < sigma = 2 is rejected") {
    MatX B(2, 1);
    B << 1, 0;
    check_throws_with([&] { relative_degrees(A, B, C, D); }, "InvalidArgument", "sigma_0 = 2 > r_0 = 1");
    check_throws_with([&] { realise_dae(A, B, C, D); }, "InvalidArgument", "sigma_i <= r_i");
  }
  SUBCASE("C never reaches the constraint") {
    MatX C0 = MatX::Zero(2, 1);
    check_throws_with([&] { relative_degrees(A, C, C0, D); }, "InvalidArgument",
                      "no finite constraint relative degree");
  }
  SUBCASE("wrong sizes") {
    check_throws_with([&] { relative_degrees(A, C, C, MatX::Zero(1, 3)); }, "InvalidArgument", "D.cols");
  }
}

namespace {
//! Theorem 2 against the dense optimum (support/dense_lq_oracle.hpp), then the real-time controller.
template <int N, int M>
void check_against_dense(const ConstrainedLqDesign<N, M>& d, double control_tol, double x_scale) {
  const DenseComparison cmp = check_theorem2_against_dense(d, control_tol, x_scale);
  const DenseProblem& p = cmp.problem;
  const DenseSolution& th = cmp.theorem2;
  const double umax = max_abs(cmp.dense.u);
  // The real-time controller applies the same law as the design.
  const ConstrainedLqController<N, M> ctl(d);
  double dctl = 0;
  for (int k = 0; k < p.N; ++k) dctl = std::max(dctl, (VecX(ctl.compute(th.x[k], k)) - th.u[k]).cwiseAbs().maxCoeff());
  CHECK(dctl <= 1e-12 * umax);  // the same arithmetic regrouped: round-off only
}
}  // namespace

TEST_CASE("Theorem2EqualsDenseQpForThePaperWeights") {
  // Q = 0, P = dt r1, R = dt r2 (eq. 54): S_N = O(1) but S_0 = O(1e-7), and T is ill-conditioned (D and D A
  // nearly parallel), so the controls keep only about six digits: compare them to 1e-5 of their largest value.
  SUBCASE("no force reference (the printed cost)") { check_against_dense(paper_design(), 1e-5, 1e-2); }
  SUBCASE("lambda_ref = 0.1") { check_against_dense(paper_design(0.1), 1e-5, 1e-2); }
}

TEST_CASE("Theorem2EqualsDenseQpWithAStateCost") {
  // With Q > 0 nothing is near-singular: the controls agree to 1e-9 relative.
  SUBCASE("pinned fingertip, m = 2") { check_against_dense(pinned_design(), 1e-9, 1e-2); }
  SUBCASE("4-link chain, tilted line, references, x* off the manifold") {
    check_against_dense(chain4_design(), 1e-9, 1e-2);
  }
}

namespace {
//! The point contact with a force-vector reference (issue 19): the paper's finger at theta0, the fingertip
//! held where it is in the frame of the surface with normal `normal`, eq. 54's weights with P = dt r1 I2,
//! designed about the force 0.1 N at `angle_deg` from the normal (lambda0 = lambda_ref = that force).
ConstrainedLqDesign<3, 2> force_vector_design(double angle_deg, const Vec2& normal, int horizon = 100) {
  auto s = ConstrainedLqSettings::paper(3, 2, 1e-3, horizon);
  return design_point_contact_lq(Chain<3>(ChainParams::paper()), normal, paper_theta0(),
                                 Vec2(0.1 * std::cos(angle_deg * kDeg), 0.1 * std::sin(angle_deg * kDeg)), s);
}
}  // namespace

TEST_CASE("PointContactDesignWithAForceVectorReference") {
  const Chain<3> chain(ChainParams::paper());
  for (const Vec2& normal : {Vec2(1, 0), Vec2(1, 0.4)}) {
    for (double angle : {20.0, -45.0}) {
      CAPTURE(angle);
      INFO("normal " << normal.transpose());
      const auto d = force_vector_design(angle, normal);
      const auto& lin = d.linearisation;
      // The reduced state of the pinned n = 3 finger: two constraints of degree 2 leave 2n - 4 = 2.
      CHECK(d.realisation.degrees.sigma == std::vector<int>{2, 2});
      CHECK(d.reduced_dim() == 2);
      // lambda0 and lambda_ref are the force vector in the surface frame.
      const Vec2 f(0.1 * std::cos(angle * kDeg), 0.1 * std::sin(angle * kDeg));
      CHECK((VecX(lin.lambda0) - VecX(f)).norm() == 0.0);
      CHECK((d.settings.lambda_ref - VecX(f)).norm() == 0.0);
      // u0 = J^T f0 with f0 = lambda_n n + lambda_t t, written out from the Jacobian alone (at rest, no gravity):
      // the same products in another order, so round-off of |J| |f| ~ 1e-2 N m.
      const Vec2 n = normal / normal.norm(), t(-n.y(), n.x());
      const Vec<3> u0 = chain.jacobian(paper_theta0()).transpose() * (f[0] * n + f[1] * t);
      INFO("u0 " << VecX(lin.u0).transpose() << " vs J^T f0 " << u0.transpose());
      CHECK((VecX(lin.u0) - VecX(u0)).norm() <= 1e-15);
      // Theorem 2 with lambda_ref in R^2 against the dense least-squares optimum. The paper's weights
      // (Q = 0) make T as ill-conditioned as for the line: the controls keep about six digits, as in
      // Theorem2EqualsDenseQpForThePaperWeights.
      check_against_dense(d, 1e-5, 1e-2);
    }
  }
}

TEST_CASE("Eq28AsPrintedAgreesWithThePsdForm") {
  const auto d = chain4_design();
  const auto r28 = solve_riccati(d.realisation.Abar, d.realisation.Bbar, d.cost, d.settings.horizon, true);
  for (size_t k = 0; k < r28.K.size(); ++k) {
    CHECK(close_rel(r28.Kx[k], d.riccati.Kx[k], 1e-9));  // same algebra, different rounding
    CHECK(close_rel(r28.feedforward[k], d.riccati.feedforward[k], 1e-9));
  }
}

TEST_CASE("Eq31TerminalTermIsTheOptimumAndTheEq34FormIsNot") {
  // x* - x0 is off the manifold in chain4_design: eqs. 23/34 give v_N = -W2^T Qf W2 V2^T (x* - x0) instead of
  // eq. 31's W2^T Qf (x0 - x*). Only eq. 31 reproduces the dense optimum.
  auto d = chain4_design();
  const DenseProblem p = dense_problem(d);
  const VecX x_init = state_on_manifold(p, 1e-2);
  const double optimum = solve_dense(p, x_init).cost;
  const double eq31 = theorem2_rollout(d, p, x_init).cost;
  auto cost34 = d.cost;
  cost34.v_N = -d.cost.Qbar_f * d.realisation.V2.transpose() * (d.cost.x_star - VecX(d.linearisation.x0));
  d.riccati = solve_riccati(d.realisation.Abar, d.realisation.Bbar, cost34, d.settings.horizon);
  const double eq34 = theorem2_rollout(d, p, x_init).cost;
  INFO("optimum " << optimum << ", eq. 31 " << eq31 << ", eq. 34 " << eq34);
  CHECK(std::abs(eq31 - optimum) <= 1e-9 * optimum);
  CHECK(eq34 > optimum * (1 + 1e-6));  // clearly suboptimal (the excess is O(1e-3) relative here)
}

TEST_CASE("PredictedCostIsTheOptimalCost") {
  // V_0(xbar) = 1/2 xbar^T S_0 xbar + v_0^T xbar + c_0 equals the dense optimum.
  const auto d = chain4_design();
  const DenseProblem p = dense_problem(d);
  const VecX x_init = state_on_manifold(p, 1e-2);
  const double optimum = solve_dense(p, x_init).cost;
  INFO("predicted " << d.predicted_cost(x_init) << ", optimum " << optimum);
  CHECK(std::abs(d.predicted_cost(x_init) - optimum) <= 1e-9 * optimum);  // Q > 0: well conditioned
}

TEST_CASE("PredictedMultiplierMatchesTheNonlinearDaeToSecondOrder") {
  // On the linear manifold (x = x0 + eps W2 z) with u = u0 + eps w, eq. 22 is the first-order expansion of the
  // DAE's multiplier (independent of dt): the error of the prediction shrinks as eps^2.
  const auto check = [](const auto& chain, const auto& constraint, const auto& d) {
    const Eigen::Index n = d.linearisation.u0.size();
    const VecX z = random_vector(d.reduced_dim(), -1, 1), w = 0.01 * random_vector(n, -1, 1);
    std::vector<double> err;
    for (double eps : {4e-3, 2e-3, 1e-3, 5e-4}) {
      const VecX x = VecX(d.linearisation.x0) + eps * d.realisation.W2 * z;
      const VecX u = VecX(d.linearisation.u0) + eps * w;
      const auto sol = contact_dynamics(chain, constraint, x, u);
      err.push_back((VecX(sol.lambda) - d.predicted_lambda(x, u)).cwiseAbs().maxCoeff());
    }
    for (size_t i = 0; i + 1 < err.size(); ++i) {
      const double ratio = err[i] / err[i + 1];
      INFO("error " << err[i] << " -> " << err[i + 1] << ", ratio " << ratio);
      CHECK(ratio > 3.5);  // second order: halving eps divides the error by 4 (3.5..4.5 allows the O(eps^3) term)
      CHECK(ratio < 4.5);
    }
  };
  check(Chain<3>(ChainParams::paper()), Constraint<1>::paper_surface(), paper_design(-1, 5));
  const Chain<3> c3(ChainParams::paper());
  check(c3, Constraint<2>::pinned(c3.fingertip(paper_theta0())), pinned_design(5));
}

TEST_CASE("ProjectionOfThePrintedEquilibriumOntoTheSurface") {
  const Chain<3> chain(ChainParams::paper());
  const Vec<3> printed(60 * kDeg, 30 * kDeg, 37 * kDeg);
  LinearisationSettings ls;
  const auto as_given = linearise_dae(chain, Constraint<1>::paper_surface(), printed, Vec<1>(0.1), ls);
  CHECK_FALSE(as_given.projected);
  CHECK(as_given.projection == EquilibriumProjection::None);
  CHECK(as_given.phi[0] == doctest::Approx(-9.08e-5).epsilon(1e-2));  // docs/reference_problem.md: 0.09 mm short
  ls.projection = EquilibriumProjection::GaussNewton;
  const auto proj = linearise_dae(chain, Constraint<1>::paper_surface(), printed, Vec<1>(0.1), ls);
  CHECK(proj.projected);
  CHECK(proj.projection_converged);
  CHECK(std::abs(proj.phi[0]) <= ls.projection_tolerance);
  CHECK(proj.phi_given[0] == as_given.phi[0]);
  // The minimum-norm step moves the posture by about |Phi| / ||J_Phi|| (a fraction of a degree), no more.
  const double moved = (proj.x0.head<3>() - printed).norm();
  CHECK(moved <= 2 * std::abs(as_given.phi[0]) / as_given.J_Phi.norm());
  // u0 is the equilibrium torque J_Phi^T lambda0 (no gravity, C(theta0, 0) = 0).
  CHECK(close_rel(proj.u0, proj.J_Phi.transpose() * 0.1, kRoundOff));
}

TEST_CASE("SteadyStateGainSolvesTheReducedDare") {
  // N = 4000: the closed-loop spectral radius is ~0.9937, and the feed-forward (the v_k recursion of eq. 29, linear
  // in the closed loop) converges like rho^N (3e-6 at N = 2000, 1e-11 at N = 4000); the gain like rho^(2N).
  const auto d = chain4_design(4000);
  const auto& ss = d.steady_state;
  REQUIRE(ss.status == SteadyStateStatus::Converged);
  CHECK(ss.spectral_radius < 1);
  const auto& c = d.cost;
  const MatX& B = d.realisation.Bbar;
  const MatX Hs = B.transpose() * ss.S * B + c.Rbar;
  const MatX K = Hs.llt().solve(B.transpose() * ss.S * c.calA);
  const MatX residual = c.calA.transpose() * ss.S * (c.calA - B * K) + c.calQ - ss.S;
  INFO("DARE residual " << residual.norm() / ss.S.norm() << ", closed-loop spectral radius " << ss.spectral_radius
                        << ", Kx_0 vs steady " << rel_err(d.riccati.Kx[0], ss.Kx) << ", feed-forward "
                        << rel_err(d.riccati.feedforward[0], ss.feedforward));
  // The DARE holds to round-off amplified by cond(Bbar^T S Bbar + Rbar) (~1e3 here) after the Newton refinement.
  CHECK(residual.norm() <= 1e-10 * ss.S.norm());
  // A long horizon's first gain and feed-forward approach the steady-state ones: the finite-horizon error decays
  // like rho^(2N) (gain) and rho^N (feed-forward), both below 1e-10 here; 1e-6 allows the recursion's own round-off
  // (it loses digits to cond(Bbar^T S Bbar + Rbar) ~ 1e3 per step on this chain).
  CHECK(close_rel(d.riccati.Kx[0], ss.Kx, 1e-6));
  CHECK(close_rel(d.riccati.feedforward[0], ss.feedforward, 1e-6));
  // After the horizon the controller applies the steady-state law.
  INFO("closed-loop spectral radius " << ss.spectral_radius);
  const ConstrainedLqController<4, 1> ctl(d);
  CHECK(ctl.uses_steady_state());
  CHECK(close_rel(ctl.gain(d.horizon() + 5), MatX(ss.Kx * d.realisation.V2.transpose()), kRoundOff));
}

TEST_CASE("ControllerClampsKAndWorksOffTheSurface") {
  const auto d = paper_design(0.1, 20);
  const ConstrainedLqController<3, 1> ctl(d);
  Vec<6> x = ctl.x0();
  x[0] -= 0.02;  // a free-flight state: the fingertip is off the surface
  const Vec<3> u0 = ctl.compute(x, 0);
  CHECK(u0.allFinite());
  CHECK(close_rel(VecX(ctl.compute(x, -3)), VecX(u0), 0.0));  // k < 0 is k = 0
  CHECK(close_rel(VecX(ctl.compute(x, 0)), d.control(VecX(x), 0), 1e-12));
  if (!ctl.uses_steady_state())
    CHECK(close_rel(VecX(ctl.compute(x, 1000)), VecX(ctl.compute(x, ctl.horizon() - 1)), 0.0));
}

TEST_CASE("BadInputIsRejectedWithAClearError") {
  const Chain<3> chain(ChainParams::paper());
  const auto surface = Constraint<1>::paper_surface();
  const auto s = ConstrainedLqSettings::paper();
  SUBCASE("rank-deficient constraint Jacobian") {
    // Stretched along x, the fingertip at (0.17, 0) cannot move along x: dPhi/dp J = 0 (rank 0).
    const auto wall = Constraint<1>::line(Vec2(1, 0), 0.17);
    check_throws_with([&] { design_constrained_lq(chain, wall, Vec<3>::Zero(), Vec<1>(0.1), s); }, "NumericalError",
                      "got rank 0");
    // Pinned while stretched: J has rank 1 < m = 2.
    const auto pin = Constraint<2>::pinned(Vec2(0.17, 0));
    check_throws_with(
        [&] { design_constrained_lq(chain, pin, Vec<3>::Zero(), Vec<2>(0.1, 0), ConstrainedLqSettings::paper(3, 2)); },
        "NumericalError", "got rank 1");
  }
  SUBCASE("weights") {
    auto bad = s;
    bad.Q = -MatX::Identity(6, 6);
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "Q must be positive semi-definite");
    bad = s;
    bad.P = -MatX::Identity(1, 1);
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "P must be positive semi-definite");
    bad = s;
    bad.Qf(0, 0) = -1;
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "Qf must be positive semi-definite");
    bad = s;
    bad.R = MatX::Zero(3, 3);
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "R must be positive definite");
    bad = s;
    bad.R(0, 1) = 1e-3;
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "R must be symmetric");
  }
  SUBCASE("sizes") {
    auto bad = s;
    bad.Q = MatX::Zero(5, 5);
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "Q must be 6 x 6, got 5 x 5");
    bad = s;
    bad.lambda_ref = VecX::Zero(2);
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "lambda_ref must be empty (the default) or have size 1, got 2");
    bad = s;
    bad.horizon = 0;
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "horizon must be >= 1");
    bad = s;
    bad.linearisation.dt = -1;
    check_throws_with([&] { design_constrained_lq(chain, surface, paper_theta0(), Vec<1>(0.1), bad); },
                      "InvalidArgument", "dt must be finite and > 0");
    const Chain<Dynamic> dyn(ChainParams::paper());
    const auto dsurf = Constraint<Dynamic>::paper_surface();
    check_throws_with([&] { design_constrained_lq(dyn, dsurf, VecX::Zero(4), VecX::Constant(1, 0.1), s); },
                      "InvalidArgument", "theta0 must have size 3, got 4");
    check_throws_with([&] { design_constrained_lq(dyn, dsurf, VecX(paper_theta0()), VecX::Zero(2), s); },
                      "InvalidArgument", "lambda0 must have size 1, got 2");
  }
}

namespace {
//! Where the closed loop went: the paper's finger on the nonlinear model, started at rest 2 mm off the
//! surface, under the constrained LQ law from k = 0 (as the tapping task switches before contact).
struct ClosedLoopReport {
  double t_contact = -1;                                                                                // [s]
  double lambda_10ms = 0, lambda_horizon = 0, lambda_end = 0, lambda_min = 1e300, lambda_max = -1e300;  // [N]
  Vec<3> theta_end = Vec<3>::Zero();                                                                    // [rad]
  double tip_y_drift = 0;  // fingertip height at the end minus at x0 [m]
  double phi_end = 0;      // [m]
};

ClosedLoopReport closed_loop(const ConstrainedLqDesign<3, 1>& d, double t_end) {
  const Chain<3> chain(ChainParams::paper());
  const auto surface = Constraint<1>::paper_surface();
  const ConstrainedLqController<3, 1> ctl(d);
  const double dt = d.settings.linearisation.dt;
  const int sub = 10;  // RK4 substeps per control period (zero-order hold)
  const double h = dt / sub;
  // Start: at rest, the posture moved (minimum norm) until the fingertip is 2 mm on the free side.
  const Vec<3> theta_off =
      project_onto_constraint(chain, Constraint<1>::line(Vec2(1, 0), -0.002), ctl.x0().head<3>().eval()).theta;
  Vec<6> x;
  x << theta_off, Vec<3>::Zero();
  const double alpha = 200;  // Baumgarte rate [1/s]: holds Phi = 0 against drift (critically damped)
  auto target = [&](const Vec<6>& s) {
    const Vec<3> q = s.head<3>(), qd = s.tail<3>();
    const double phi = surface.value(chain.fingertip(q))[0];
    const double phidot = (constraint_jacobian(chain, surface, q) * qd)[0];
    return Vec<1>(-2 * alpha * phidot - alpha * alpha * phi);
  };
  ClosedLoopReport rep;
  bool contact = false;
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int k = 0; k < steps; ++k) {
    const Vec<3> u = ctl.compute(x, k);
    for (int j = 0; j < sub; ++j) {
      if (!contact) {
        const Vec<6> xn = rk4_step([&](const Vec<6>& s) { return free_dynamics(chain, s, u); }, x, h);
        if (surface.value(chain.fingertip(xn.head<3>().eval()))[0] >= 0) {
          // Contact: put the fingertip on the surface and apply a perfectly plastic impact, which removes the
          // normal fingertip velocity: thetadot+ = thetadot - M^-1 J^T (J M^-1 J^T)^-1 J thetadot.
          const Vec<3> q = project_onto_constraint(chain, surface, xn.head<3>().eval()).theta;
          const Mat<1, 3> J = constraint_jacobian(chain, surface, q);
          const Eigen::LLT<Mat<3, 3>> M(chain.mass_matrix(q));
          const Vec<3> Y = M.solve(J.transpose());
          const Vec<3> qd = xn.tail<3>() - Y * ((J * xn.tail<3>())[0] / (J * Y)[0]);
          x << q, qd;
          contact = true;
          rep.t_contact = k * dt + (j + 1) * h;
        } else {
          x = xn;
        }
      } else {
        x = rk4_step([&](const Vec<6>& s) { return contact_dynamics(chain, surface, s, u, target(s)).xdot; }, x, h);
      }
    }
    if (contact) {
      const double lam = contact_dynamics(chain, surface, x, ctl.compute(x, k + 1), target(x)).lambda[0];
      const double t = (k + 1) * dt;
      if (t <= rep.t_contact + 0.010) rep.lambda_10ms = lam;
      if (k + 1 == d.horizon()) rep.lambda_horizon = lam;
      rep.lambda_end = lam;
      rep.lambda_min = std::min(rep.lambda_min, lam);
      rep.lambda_max = std::max(rep.lambda_max, lam);
    }
  }
  rep.theta_end = x.head<3>();
  rep.tip_y_drift = chain.fingertip(x.head<3>().eval()).y() - chain.fingertip(ctl.x0().head<3>().eval()).y();
  rep.phi_end = surface.value(chain.fingertip(x.head<3>().eval()))[0];
  return rep;
}

void report(const std::string& name, const ClosedLoopReport& r, const Vec<3>& theta0) {
  MESSAGE(name << ": contact at " << r.t_contact * 1e3 << " ms; lambda 10 ms after contact " << r.lambda_10ms
               << " N, at the end of the horizon " << r.lambda_horizon << " N, at the end " << r.lambda_end
               << " N (min " << r.lambda_min << ", max " << r.lambda_max
               << "); theta_end - theta0 = " << ((r.theta_end - theta0) / kDeg).transpose()
               << " deg; fingertip height drift " << r.tip_y_drift * 1e3 << " mm; Phi_end " << r.phi_end);
}
}  // namespace

TEST_CASE("ClosedLoopFromTwoMillimetresOffTheSurface") {
  // The nonlinear model under the law: RK4 on free_dynamics until the fingertip reaches the surface, a
  // plastic impact, then RK4 on contact_dynamics (Baumgarte-stabilised). 100-step horizon (the paper's
  // 500-600 ms window), then the law after the horizon; 400 ms in all.
  const double t_end = 0.4;
  const ClosedLoopReport a = closed_loop(paper_design(-1, 100), t_end);
  const ClosedLoopReport b = closed_loop(paper_design(0.1, 100), t_end);
  const ClosedLoopReport c = closed_loop(paper_design(0.1, 400), t_end);
  report(std::string("printed cost (eq. 54), N = 100"), a, paper_theta0());
  report(std::string("lambda_ref = 0.1, N = 100 then the law after the horizon"), b, paper_theta0());
  report(std::string("lambda_ref = 0.1, N = 400 (the whole run)"), c, paper_theta0());
  // docs/reference_problem.md: with the printed cost nothing keeps lambda at 0.1: the law cancels u0's push (the regulator
  // wants lambda = 0, and V2^T discards the gap), so the fingertip either never reaches the surface or
  // presses with almost no force.
  CHECK((a.t_contact < 0 || std::abs(a.lambda_end) < 0.05));
  // With the force reference the force is held inside the horizon. The bound (20 %) is loose on purpose:
  // the claim is qualitative, the figures are in the messages above.
  REQUIRE(b.t_contact > 0);
  REQUIRE(c.t_contact > 0);
  CHECK(std::abs(b.lambda_horizon - 0.1) < 0.02);
  CHECK(std::abs(c.lambda_end - 0.1) < 0.02);
  CHECK(std::abs(c.phi_end) < 1e-6);  // the contact is maintained (Baumgarte keeps Phi at round-off level)
}
