// The discretisations (zoh.hpp) against closed forms and a fine-step integration of the linear ODE, and the
// contact design's reduced continuous model (ReducedContinuousModel) against an integration of the linearised
// DAE itself, with its multiplier eliminated independently of the realisation.
#include <Eigen/LU>
#include <cmath>
#include <functional>
#include <string>

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/zoh.hpp"
#include "support/paper_fixtures.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {

//! x' = F x + G u with u held, integrated over dt by `steps` classical RK4 steps: the independent reference.
VecX rk4_linear(const MatX& F, const MatX& G, const VecX& x0, const VecX& u, double dt, int steps) {
  const double h = dt / steps;
  const VecX g = G * u;
  VecX x = x0;
  for (int i = 0; i < steps; ++i) {
    const VecX k1 = F * x + g;
    const VecX k2 = F * (x + 0.5 * h * k1) + g;
    const VecX k3 = F * (x + 0.5 * h * k2) + g;
    const VecX k4 = F * (x + h * k3) + g;
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

//! The discrete model by integrating each column: A e_i from x = e_i, u = 0; B e_j from x = 0, u = e_j.
DiscreteLinearModel integrated(const MatX& F, const MatX& G, double dt, int steps) {
  DiscreteLinearModel m{MatX(F.rows(), F.cols()), MatX(G.rows(), G.cols())};
  for (Eigen::Index i = 0; i < F.cols(); ++i)
    m.A.col(i) = rk4_linear(F, G, VecX::Unit(F.rows(), i), VecX::Zero(G.cols()), dt, steps);
  for (Eigen::Index j = 0; j < G.cols(); ++j)
    m.B.col(j) = rk4_linear(F, G, VecX::Zero(F.rows()), VecX::Unit(G.cols(), j), dt, steps);
  return m;
}

MatX random_matrix(Eigen::Index rows, Eigen::Index cols) {
  MatX m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) m.col(j) = random_vector(rows, -1, 1);
  return m;
}

bool throws_with(const std::function<void()>& f, const std::string& text) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return std::string(e.what()).find(text) != std::string::npos;
  }
  return false;
}

}  // namespace

// The double integrator's exponential is a polynomial: e^{F t} = I + F t (F^2 = 0), and the ZOH input matrix
// int_0^t e^{F s} ds G = (t^2/2, t). Tolerance kRoundOff: the augmented matrix is nilpotent (X^3 = 0), so the
// Pade approximant matches its Taylor series exactly and only round-off of a few O(1) flops remains.
TEST_CASE("TheZohOfADoubleIntegratorIsItsClosedForm") {
  for (double dt : {1e-3, 0.37, 5.0}) {
    const MatX F = (MatX(2, 2) << 0, 1, 0, 0).finished();
    const MatX G = (MatX(2, 1) << 0, 1).finished();
    const DiscreteLinearModel m = discretise(F, G, dt, Discretisation::ZeroOrderHold);
    CHECK(close_rel(m.A, (MatX(2, 2) << 1, dt, 0, 1).finished(), kRoundOff));
    CHECK(close_rel(m.B, (MatX(2, 1) << dt * dt / 2, dt).finished(), kRoundOff));
  }
}

// A rotation at w rad/s: e^{F t} = [[c, s], [-s, c]] and int_0^t e^{F s} ds (0, 1) = ((1 - c)/w, s/w), c = cos wt,
// s = sin wt. From w t = 0.4 (a control period of a fast mode) to 30 (several squarings). Tolerance 1e-13 relative:
// the scaling and squaring of a normal matrix of norm w t <= 30 takes at most 5 squarings, each of which at most
// doubles a relative error that starts at a few ulps (Higham 2005); 1e-13 is ~500 ulps.
TEST_CASE("TheZohOfARotationIsItsClosedForm") {
  const double w = 400;
  for (double dt : {1e-3, 0.025, 0.075}) {
    const MatX F = (MatX(2, 2) << 0, w, -w, 0).finished();
    const MatX G = (MatX(2, 1) << 0, 1).finished();
    const DiscreteLinearModel m = discretise(F, G, dt, Discretisation::ZeroOrderHold);
    const double c = std::cos(w * dt), s = std::sin(w * dt);
    CHECK(close_rel(m.A, (MatX(2, 2) << c, s, -s, c).finished(), 1e-13));
    CHECK(close_rel(m.B, (MatX(2, 1) << (1 - c) / w, s / w).finished(), 1e-13));
  }
}

// A random 6-state, 3-input system with entries up to 300 /s (||F dt|| ~ 1 at dt = 1 ms, a light finger's
// contact dynamics), against 2000 RK4 steps of the ODE itself. Tolerance 1e-11 relative: RK4's truncation over
// steps of h ||F|| ~ 5e-4 is ~(5e-4)^5 / 120 per step, far below round-off; the round-off of 2000 steps of a
// 6-vector update is ~2000 x a few ulps ~ 1e-12, and the exponential's own error is ~1e-15.
TEST_CASE("TheZohMatchesAFineStepIntegrationOfTheLinearOde") {
  const MatX F = 300 * random_matrix(6, 6) / std::sqrt(6.0);
  const MatX G = random_matrix(6, 3);
  const double dt = 1e-3;
  const DiscreteLinearModel m = discretise(F, G, dt, Discretisation::ZeroOrderHold);
  const DiscreteLinearModel ref = integrated(F, G, dt, 2000);
  CHECK(rel_err(m.A, ref.A) < 1e-11);
  CHECK(rel_err(m.B, ref.B) < 1e-11);
  // And explicit Euler is the paper's I + dt F, dt G, bit for bit (the same expression as eq. 20's).
  const DiscreteLinearModel e = discretise(F, G, dt, Discretisation::ExplicitEuler);
  CHECK(e.A == MatX(MatX::Identity(6, 6) + dt * F));
  CHECK(e.B == MatX(dt * G));
  // Euler's error against the exact model is O(dt^2 ||F||^2): it is what the ZOH removes.
  CHECK(rel_err(e.A, ref.A) > 1e-3);
}

TEST_CASE("BadInputToTheDiscretisationIsNamed") {
  const MatX F = MatX::Identity(2, 2), G = MatX::Ones(2, 1);
  CHECK(throws_with([&] { discretise(MatX::Ones(2, 3), G, 1e-3, Discretisation::ZeroOrderHold); }, "F must be square"));
  CHECK(throws_with([&] { discretise(F, MatX::Ones(3, 1), 1e-3, Discretisation::ZeroOrderHold); }, "G.rows"));
  CHECK(throws_with([&] { discretise(F, G, 0, Discretisation::ZeroOrderHold); }, "dt must be finite and > 0"));
  MatX bad = F;
  bad(0, 1) = NAN;
  CHECK(throws_with([&] { discretise(bad, G, 1e-3, Discretisation::ExplicitEuler); }, "F"));
  CHECK(throws_with([&] { matrix_exponential(MatX::Ones(2, 3)); }, "must be square"));
}

namespace {
ConstrainedLqDesign<3, 1> paper_design(Discretisation how) {
  ConstrainedLqSettings s = ConstrainedLqSettings::paper(3, 1, 1e-3, 250);
  s.lambda_ref = VecX::Constant(1, 0.1);
  s.discretisation = how;
  return design_constrained_lq(paper_chain(), paper_surface(), paper_theta0(), Vec<1>(0.1), s);
}
}  // namespace

// The reduced continuous model of the paper's finger is what eq. 21 discretises: the Euler design's Abar, Bbar are
// I + dt F, dt G of it. Tolerance 1e-12 relative: Abar = V2^T (I + dt F_x) W2 and I + dt V2^T F_x W2 differ by
// V2^T W2 - I, the round-off of T^-1 (equilibrated condition ~1e3, so ~1e3 ulps).
TEST_CASE("TheEulerDesignIsTheEulerStepOfTheReducedContinuousModel") {
  const auto d = paper_design(Discretisation::ExplicitEuler);
  const Eigen::Index nr = d.reduced_dim();
  const MatX I = MatX::Identity(nr, nr);
  CHECK(rel_err(d.realisation.Abar, MatX(I + 1e-3 * d.continuous.F)) < 1e-12);
  CHECK(rel_err(d.realisation.Bbar, MatX(1e-3 * d.continuous.G)) < 1e-12);
}

// The ZOH of the reduced model is the flow of the linearised DAE itself over one period: from a state on the
// constraint manifold, delta x = W2 xbar, with delta u held, integrate delta x' = F_x dx + F_u du + F_lambda dlambda
// with the multiplier that keeps the fingertip's normal acceleration zero, computed here from the full-state
// Jacobians (not from Dbar): dlambda = -(D_c F_x F_lambda)^-1 (D_c F_x^2 dx + D_c F_x F_u du), D_c = [J_Phi, 0].
// The state stays on the manifold and V2^T delta x(dt) = A_zoh xbar + B_zoh du. Tolerance 1e-10 relative: the
// integration's round-off as above (1e-12), amplified by eliminating the multiplier (the products D_c F_x F_lambda
// are ~1e2 smaller than their factors' norms) and by W2's condition (~1e3).
TEST_CASE("TheZohOfTheReducedModelIsTheFlowOfTheLinearisedDae") {
  const auto d = paper_design(Discretisation::ZeroOrderHold);
  const auto& lin = d.linearisation;
  const MatX Fx = lin.F_x, Fu = lin.F_u, Fl = lin.F_lambda;
  MatX Dc = MatX::Zero(1, 6);
  Dc.leftCols(3) = lin.J_Phi;
  const MatX G = Dc * Fx * Fl;
  const MatX lx = -G.partialPivLu().solve(Dc * Fx * Fx), lu = -G.partialPivLu().solve(Dc * Fx * Fu);
  const MatX Fc = Fx + Fl * lx, Gc = Fu + Fl * lu;  // the constrained linear flow in the full state
  const VecX xbar = random_vector(d.reduced_dim(), -0.01, 0.01), du = random_vector(3, -1e-3, 1e-3);
  const VecX x1 = rk4_linear(Fc, Gc, d.realisation.W2 * xbar, du, 1e-3, 2000);
  const VecX expect = d.realisation.Abar * xbar + d.realisation.Bbar * du;
  CHECK(rel_err(VecX(d.realisation.V2.transpose() * x1), expect) < 1e-10);
  CHECK(rel_err(VecX(d.realisation.W2 * (d.realisation.V2.transpose() * x1)), x1) < 1e-10);  // on the manifold
  // The multiplier of eq. 22 is this continuous one: Dbar = lx W2, Ebar = lu, for either discretisation.
  CHECK(rel_err(d.realisation.Dbar, MatX(lx * d.realisation.W2)) < 1e-8);
  CHECK(rel_err(d.realisation.Ebar, lu) < 1e-8);
}

// For the paper's finger the two discrete models differ by O(dt^2): e^{F dt} - (I + dt F) = dt^2 F^2 / 2 + ..., and
// both designed loops are stable on the exact model.
TEST_CASE("ForThePaperFingerEulerAndZohAreCloseAndBothLoopsStable") {
  const auto e = paper_design(Discretisation::ExplicitEuler);
  const auto z = paper_design(Discretisation::ZeroOrderHold);
  const double dt = 1e-3;
  const MatX F2 = e.continuous.F * e.continuous.F;
  const double bound = dt * dt * F2.norm();  // ||sum_{j>=2} (F dt)^j / j!|| <= dt^2 ||F^2|| when ||F dt|| << 1
  CHECK((z.realisation.Abar - e.realisation.Abar).norm() <= bound);
  CHECK((z.realisation.Abar - e.realisation.Abar).norm() > 0);
  CHECK(z.realisation.Dbar == e.realisation.Dbar);  // eq. 22 does not depend on the discretisation
  CHECK(z.realisation.Ebar == e.realisation.Ebar);
  CHECK(e.loop.stable());
  CHECK(z.loop.stable());
  CHECK(z.loop.spectral_radius == z.loop.design_model_spectral_radius);  // the ZOH design's own model is the exact one
}

TEST_CASE("TheReducedContinuousModelNeedsConstraintsOnPositions") {
  DaeRealisation re;
  re.degrees.sigma = {1};
  re.degrees.r = {1};
  try {
    reduce_continuous(re, MatX::Zero(2, 2), MatX::Zero(2, 1), 1e-3);
    CHECK(false);
  } catch (const NumericalError& e) {
    CHECK(std::string(e.what()).find("sigma_0 = 1") != std::string::npos);
  }
}
