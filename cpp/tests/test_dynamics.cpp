// Free and constrained forward dynamics: analytic Jacobians against central differences,
// and the DAE solution against the constraint and a dense KKT solve.
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <type_traits>

#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/numdiff.hpp"
#include "finger_lq/model/spd_factor.hpp"
#include "finger_lq/model/spd_inverse.hpp"
#include "finger_lq/sim/impact.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {
ChainParams rich_params(int n) {
  ChainParams p = ChainParams::uniform(n);
  for (int i = 0; i < n; ++i) {
    p.com_offsets[i] = p.lengths[i] * 0.6;
    p.inertias[i] = p.masses[i] * p.lengths[i] * p.lengths[i] / 12.0;
  }
  p.gravity = Vec2(0.5, -9.81);
  return p;
}
const double deg = M_PI / 180.0;
}  // namespace

TEST_CASE("FreeDynamicsJacobiansMatchCentralDifferences") {
  for (int n : {3, 6}) {
    const Chain<Dynamic> chain(n == 3 ? ChainParams::paper() : rich_params(n));
    for (int trial = 0; trial < 5; ++trial) {
      const VecX x = random_vector(2 * n, -2, 2), u = random_vector(n, -0.05, 0.05);
      MatX Fx, Fu, Fx_fd, Fu_fd;
      free_dynamics(chain, x, u, &Fx, &Fu);
      free_dynamics_numdiff(chain, x, u, &Fx_fd, &Fu_fd);
      INFO("n = " << n << " rel err F_x " << rel_err(Fx, Fx_fd) << ", F_u " << rel_err(Fu, Fu_fd));
      CHECK(close_rel(Fx, Fx_fd, kCentralDiff));
      CHECK(close_rel(Fu, Fu_fd, kCentralDiff));
      CHECK(Fx != Fx_fd);  // not bit-identical: the analytic path is really analytic
    }
  }
}

TEST_CASE("FixedSizeLongChainJacobiansMatchCentralDifferencesAndTheRunTimeSizedOnes") {
  // n > 3 forms F_x and F_u from one inverse of M's LDL^T and two products (forward_dynamics_jacobians), for a
  // fixed N and for the run-time-sized chain alike: both against central differences (kCentralDiff: their
  // truncation and round-off, as above) and against each other (kRoundOff: the same arithmetic, regrouped at
  // most by the products' vectorisation).
  const Chain<6> fixed(rich_params(6));
  const Chain<Dynamic> dyn(rich_params(6));
  for (int trial = 0; trial < 5; ++trial) {
    const Vec<12> x = random_vector(12, -2, 2);
    const Vec<6> u = random_vector(6, -0.05, 0.05);
    Mat<12, 12> Fx;
    Mat<12, 6> Fu;
    MatX FxX, FuX, Fx_fd, Fu_fd;
    free_dynamics(fixed, x, u, &Fx, &Fu);
    free_dynamics(dyn, VecX(x), VecX(u), &FxX, &FuX);
    free_dynamics_numdiff(fixed, x, u, &Fx_fd, &Fu_fd);
    INFO("rel err F_x " << rel_err(MatX(Fx), Fx_fd) << ", F_u " << rel_err(MatX(Fu), Fu_fd));
    CHECK(close_rel(MatX(Fx), Fx_fd, kCentralDiff));
    CHECK(close_rel(MatX(Fu), Fu_fd, kCentralDiff));
    CHECK(close_rel(MatX(Fx), FxX, kRoundOff));
    CHECK(close_rel(MatX(Fu), FuX, kRoundOff));
  }
}

TEST_CASE("FixedSizeDynamicsEqualsRunTimeSize") {
  const Chain<3> fixed(ChainParams::paper());
  const Chain<Dynamic> dyn(ChainParams::paper());
  const Vec<6> x = random_vector(6, -1, 1);
  const Vec<3> u = random_vector(3, -0.1, 0.1);
  Mat<6, 6> Fx3;
  MatX FxX;
  const Vec<6> a = free_dynamics(fixed, x, u, &Fx3);
  const VecX b = free_dynamics(dyn, VecX(x), VecX(u), &FxX);
  CHECK(close_rel(a, b, kRoundOff));
  CHECK(close_rel(Fx3, FxX, kRoundOff));
}

TEST_CASE("ConstrainedDynamicsJacobiansMatchCentralDifferences") {
  const Chain<Dynamic> chain(rich_params(4));
  const auto line = Constraint<Dynamic>::line(Vec2(std::cos(0.3), std::sin(0.3)), 0.05);
  const auto pin = Constraint<Dynamic>::pinned(Vec2(0.1, 0.05));
  for (const auto* c : {&line, &pin}) {
    const VecX x = random_vector(8, -2, 2), u = random_vector(4, -0.05, 0.05);
    const VecX lambda = random_vector(c->count(), -0.5, 0.5);
    MatX Fx, Fu, Fl, Fx_fd, Fu_fd, Fl_fd;
    constrained_dynamics(chain, *c, x, u, lambda, &Fx, &Fu, &Fl);
    constrained_dynamics_numdiff(chain, *c, x, u, lambda, &Fx_fd, &Fu_fd, &Fl_fd);
    CHECK(close_rel(Fx, Fx_fd, kCentralDiff));
    CHECK(close_rel(Fu, Fu_fd, kCentralDiff));
    CHECK(close_rel(Fl, Fl_fd, kCentralDiff));
    CHECK(Fl != Fl_fd);
  }
}

TEST_CASE("ContactDynamicsSatisfiesAccelerationConstraint") {
  // J_Phi thetaddot + Jdot_Phi thetadot = 0 (the twice-differentiated eq. 3) to round-off,
  // and the same (thetaddot, lambda) as a dense LU solve of the full KKT matrix.
  const Chain<Dynamic> chain(rich_params(4));
  const auto line = Constraint<Dynamic>::line(Vec2(1, 0.4), 0.02);
  const auto pin = Constraint<Dynamic>::pinned(Vec2(0.1, 0.05));
  for (const auto* c : {&line, &pin}) {
    const int m = c->count();
    const VecX x = random_vector(8, -2, 2), u = random_vector(4, -0.05, 0.05);
    const auto sol = contact_dynamics(chain, *c, x, u);
    const VecX q = x.head(4), qd = x.tail(4), qdd = sol.xdot.tail(4);
    const MatX JPhi = constraint_jacobian(chain, *c, q);
    const VecX gamma = c->jacobian() * chain.jacobian_dot_times_velocity(q, qd);
    const VecX residual = JPhi * qdd + gamma;
    CHECK(residual.cwiseAbs().maxCoeff() <=
          kRoundOff * (JPhi.cwiseAbs().maxCoeff() * qdd.cwiseAbs().maxCoeff() + gamma.cwiseAbs().maxCoeff()));
    MatX K = MatX::Zero(4 + m, 4 + m);
    K.topLeftCorner(4, 4) = chain.mass_matrix(q);
    K.topRightCorner(4, m) = JPhi.transpose();
    K.bottomLeftCorner(m, 4) = JPhi;
    VecX rhs(4 + m);
    rhs << u - chain.nonlinear_effects(q, qd), -gamma;
    const VecX z = K.fullPivLu().solve(rhs);
    // The KKT matrix of a chain with 1 cm links has condition ~1e6, so the two solves agree
    // to ~1e-10 relative rather than machine precision.
    CHECK(close_rel(qdd, VecX(z.head(4)), 1e-9));
    CHECK(close_rel(sol.lambda, VecX(z.tail(m)), 1e-9));
    // With that lambda, constrained_dynamics gives the same acceleration (eq. 17).
    CHECK(close_rel(constrained_dynamics(chain, *c, x, u, sol.lambda), sol.xdot, 1e-9));
  }
}

TEST_CASE("PaperEquilibriumTorqueHoldsTheFingerAtRestWithLambda0") {
  // u0 = J_Phi^T lambda0 at the contact posture: contact_dynamics returns zero acceleration
  // and lambda = lambda0 (the sign convention of docs/reference_problem.md: lambda > 0 presses).
  const Chain<3> chain(ChainParams::paper());
  const auto surface = Constraint<1>::paper_surface();
  const Vec<3> theta0(60 * deg, 30 * deg, std::acos(-0.6) - 90 * deg);
  // acos(-0.6) is phi_3 = theta1 + theta2 + theta3 => theta3 = acos(-0.6) - 90 deg = 36.87 deg.
  CHECK(std::abs(theta0[2] / deg - 36.8699) < 1e-4);
  CHECK(std::abs(surface.value(chain.fingertip(theta0))[0]) < 1e-15);
  const Vec<1> lambda0(0.1);
  const Vec<3> u0 = constraint_jacobian(chain, surface, theta0).transpose() * lambda0;
  Vec<6> x0;
  x0 << theta0, Vec<3>::Zero();
  const auto sol = contact_dynamics(chain, surface, x0, u0);
  CHECK(sol.lambda[0] == doctest::Approx(0.1).epsilon(1e-12));
  CHECK(sol.xdot.cwiseAbs().maxCoeff() < 1e-12);
  // The printed 37 deg leaves the fingertip 0.09 mm short of the surface (docs/reference_problem.md).
  const Vec<3> printed(60 * deg, 30 * deg, 37 * deg);
  CHECK(surface.value(chain.fingertip(printed))[0] == doctest::Approx(-9.08e-5).epsilon(1e-2));
}

// ---- analytic second derivatives (full DDP), each against central differences of the analytic
// first derivatives they differentiate: an independent route (differences of a different function).

TEST_CASE("InverseDynamicsHessianMatchesDifferencesOfItsGradient") {
  for (int n : {3, 6}) {
    const Chain<Dynamic> chain(n == 3 ? ChainParams::paper() : rich_params(n));
    for (int trial = 0; trial < 5; ++trial) {
      const VecX x = random_vector(2 * n, -2, 2), a = random_vector(n, -50, 50), mu = random_vector(n, -1, 1);
      const Vec2 f = random_vector(2, -1, 1);
      // g(x) = d(mu^T tau)/dx = [D_q^T mu; D_v^T mu] from the analytic first derivatives.
      auto gradient = [&](const VecX& xx) {
        MatX D_q, D_v;
        chain.inverse_dynamics_derivatives(xx.head(n), xx.tail(n), a, f, &D_q, &D_v);
        VecX g(2 * n);
        g << D_q.transpose() * mu, D_v.transpose() * mu;
        return g;
      };
      const MatX H_fd = central_difference(gradient, x, 2 * n);
      MatX H_qq, H_qv, H_vv;
      chain.inverse_dynamics_hessian(x.head(n), x.tail(n), a, f, mu, H_qq, H_qv, H_vv);
      MatX H(2 * n, 2 * n);
      H << H_qq, H_qv, H_qv.transpose(), H_vv;
      INFO("n = " << n << " rel err " << rel_err(H, H_fd));
      CHECK(close_rel(H, H_fd, kCentralDiff));
      CHECK((H_qq - H_qq.transpose()).norm() <= kRoundOff * H_qq.norm());  // symmetric by construction
      // d(M v)/dtheta for a fixed v, against differences of M(theta) v.
      const VecX v = random_vector(n, -1, 1);
      MatX Y;
      chain.mass_matrix_product_derivative(x.head(n), v, Y);
      const MatX Y_fd =
          central_difference([&](const VecX& q) { return (chain.mass_matrix(q) * v).eval(); }, x.head(n).eval(), n);
      INFO("rel err d(Mv)/dtheta " << rel_err(Y, Y_fd));
      CHECK(close_rel(Y, Y_fd, kCentralDiff));
    }
  }
}

TEST_CASE("FreeDynamicsSecondOrderMatchesDifferencesOfTheJacobians") {
  for (int n : {3, 6}) {
    const Chain<Dynamic> chain(n == 3 ? ChainParams::paper() : rich_params(n));
    for (int trial = 0; trial < 5; ++trial) {
      const VecX x = random_vector(2 * n, -2, 2), u = random_vector(n, -0.05, 0.05), c = random_vector(n, -1, 1);
      VecX p = VecX::Zero(2 * n);
      p.tail(n) = c;  // c^T thetaddot = p^T F
      auto grad_x = [&](const VecX& xx) {
        MatX F_x;
        free_dynamics(chain, xx, u, &F_x);
        return (F_x.transpose() * p).eval();
      };
      auto grad_u = [&](const VecX& xx) {
        MatX F_u;
        free_dynamics(chain, xx, u, nullptr, &F_u);
        return (F_u.transpose() * p).eval();
      };
      const MatX Hxx_fd = central_difference(grad_x, x, 2 * n), Hux_fd = central_difference(grad_u, x, n);
      MatX Hxx, Hux;
      free_dynamics_second_order(chain, x, u, c, Hxx, Hux);
      INFO("n = " << n << " rel err H_xx " << rel_err(Hxx, Hxx_fd) << ", H_ux " << rel_err(Hux, Hux_fd));
      CHECK(close_rel(Hxx, Hxx_fd, kCentralDiff));
      CHECK(close_rel(Hux, Hux_fd, kCentralDiff));
      CHECK(Hxx == Hxx.transpose());  // the blocks are mirrored, not computed twice
    }
  }
}

namespace {
// A random SPD matrix Q diag(d) Q^T with eigenvalues d spread over [1, kappa] (condition number
// kappa), Q orthogonal from a QR of a random matrix.
template <int N>
Mat<N, N> random_spd(int n, double kappa) {
  const MatX G = MatX::NullaryExpr(n, n, [] { return uniform(-1, 1); });
  const MatX Q = Eigen::HouseholderQR<MatX>(G).householderQ();
  VecX d(n);
  for (int i = 0; i < n; ++i) d[i] = std::pow(kappa, n == 1 ? 0.0 : double(i) / (n - 1));
  return Mat<N, N>(Q * d.asDiagonal() * Q.transpose());
}

template <int N>
void check_spd_factor(int n) {
  const double eps = std::numeric_limits<double>::epsilon();
  for (double kappa : {1.0, 1e2, 1e6}) {
    const Mat<N, N> A = random_spd<N>(n, kappa);
    SpdFactor<N> f;
    REQUIRE(f.compute(A));
    // Solve: LDL^T is backward stable for SPD A, so the residual relative to |A| |X| is a small
    // multiple of n eps whatever kappa is (bound ~ n eps; 10 n eps leaves room for the norms).
    const MatX B = MatX::NullaryExpr(n, 4, [] { return uniform(-1, 1); });
    Mat<N, Dynamic> X = B;
    f.solve_in_place(X);
    CHECK((A * X - B).norm() <= 10 * n * eps * A.norm() * X.norm());
    // Inverse against Eigen's LLT (an independent implementation): both carry a forward error of
    // about kappa n eps, so they agree to 10 kappa n eps relative.
    Mat<N, N> Ainv;
    f.inverse(Ainv);
    const MatX ref = Eigen::LLT<MatX>(MatX(A)).solve(MatX::Identity(n, n));
    CHECK((Ainv - ref).norm() <= 10 * kappa * n * eps * ref.norm());
    CHECK(Ainv == Ainv.transpose());  // mirrored, exactly symmetric
  }
  // Not positive definite: indefinite, singular (a zero pivot), NaN. compute() says so and every
  // solve returns NaN, so a caller's finite check sees it.
  Mat<N, N> bad = random_spd<N>(n, 10);
  bad(n - 1, n - 1) = -bad(n - 1, n - 1) - 1;  // makes the last pivot negative
  Mat<N, N> singular = Mat<N, N>::Identity(n, n);
  singular(0, 0) = 0;
  Mat<N, N> nan = Mat<N, N>::Identity(n, n);
  nan(n - 1, 0) = std::numeric_limits<double>::quiet_NaN();
  for (const Mat<N, N>* M : {&bad, &singular, &nan}) {
    SpdFactor<N> f;
    CHECK_FALSE(f.compute(*M));
    CHECK_FALSE(f.ok());
    Vec<N> b = Vec<N>::Ones(n);
    f.solve_in_place(b);
    CHECK_FALSE(b.allFinite());
  }
}

template <int N>
void check_spd_inverse() {
  const double eps = std::numeric_limits<double>::epsilon();
  for (double kappa : {1.0, 1e2, 1e6}) {
    const Mat<N, N> A = random_spd<N>(N, kappa);
    SpdInverse<N> f;
    REQUIRE(f.compute(A));
    // Against Eigen's LLT (an independent implementation): the adjugate's cofactors and
    // determinant carry relative errors of a few eps |A|^2 / their size, so the inverse has a
    // forward error of about kappa eps, as the Cholesky one has: agreement to 10 kappa N eps.
    const MatX ref = Eigen::LLT<MatX>(MatX(A)).solve(MatX::Identity(N, N));
    Mat<N, N> Ainv;
    f.inverse(Ainv);
    CHECK((Ainv - ref).norm() <= 10 * kappa * N * eps * ref.norm());
    CHECK(Ainv == Ainv.transpose());  // built from the lower triangle's cofactors: exactly symmetric
    // Solving by X = A^-1 B is not backward stable: the residual relative to |A| |X| grows with
    // kappa (Higham, Accuracy and Stability, sec. 14.1: |b - A x| <= c_n u |A| |A^-1| |b|), so the
    // bound is 10 kappa N eps, not SpdFactor's kappa-free 10 N eps.
    const MatX B = MatX::NullaryExpr(N, 4, [] { return uniform(-1, 1); });
    Mat<N, Dynamic> X = B;
    f.solve_in_place(X);
    CHECK((A * X - B).norm() <= 10 * kappa * N * eps * A.norm() * X.norm());
    // solve() and solve_in_place() form the same product A^-1 B, perhaps summed in another order
    // (Eigen picks the kernel per expression): each entry is a length-N dot product, so they
    // differ by at most 2 N eps |A^-1| |B|.
    CHECK((f.solve(B) - X).norm() <= 2 * N * eps * Ainv.norm() * B.norm());
  }
  // Not positive definite (Sylvester: a leading minor <= 0): indefinite in the last pivot, a zero
  // first pivot, a negative first pivot with a positive determinant (N = 2: diag(-1, -1)), NaN.
  Mat<N, N> bad = random_spd<N>(N, 10);
  bad(N - 1, N - 1) = -bad(N - 1, N - 1) - 1;
  Mat<N, N> singular = Mat<N, N>::Identity();
  singular(0, 0) = 0;
  Mat<N, N> negative = -Mat<N, N>::Identity();
  Mat<N, N> nan = Mat<N, N>::Identity();
  nan(N - 1, 0) = std::numeric_limits<double>::quiet_NaN();
  for (const Mat<N, N>* M : {&bad, &singular, &negative, &nan}) {
    SpdInverse<N> f;
    CHECK_FALSE(f.compute(*M));
    CHECK_FALSE(f.ok());
    Vec<N> b = Vec<N>::Ones();
    f.solve_in_place(b);
    CHECK_FALSE(b.allFinite());
  }
}
}  // namespace

// A run-time-sized chain of three links computes by the fixed-size code (Chain::fixed_size_twin, issue 17 item 1).
TEST_CASE("RunTimeSizedThreeLinkChainDispatchesToTheFixedSizeCode") {
  const Chain<3> fixed(ChainParams::paper());
  const Chain<Dynamic> dyn(ChainParams::paper());
  REQUIRE(dyn.fixed_size_twin() != nullptr);
  CHECK(Chain<Dynamic>(rich_params(4)).fixed_size_twin() == nullptr);
  CHECK(fixed.fixed_size_twin() == nullptr);
  const Chain<Dynamic> copy = dyn;
  CHECK(copy.fixed_size_twin() == dyn.fixed_size_twin());  // shared, not rebuilt
  CHECK(Constraint<Dynamic>::paper_surface().fixed_size_twin1() != nullptr);
  CHECK(Constraint<Dynamic>::paper_surface().fixed_size_twin2() == nullptr);
  CHECK(Constraint<Dynamic>::pinned(Vec2(0.1, 0.05)).fixed_size_twin2() != nullptr);
  CHECK(Constraint<1>::paper_surface().fixed_size_twin1() == nullptr);
  for (int trial = 0; trial < 5; ++trial) {
    const Vec<6> x = random_vector(6, -1, 1);
    const Vec<3> u = random_vector(3, -0.1, 0.1), c = random_vector(3, -1, 1);
    // Free dynamics: the same compiled function on the same numbers, so equal bit for bit.
    Mat<6, 6> Fx3, Hxx3;
    Mat<6, 3> Fu3;
    Mat<3, 6> Hux3;
    MatX FxX, FuX, HxxX, HuxX;
    const Vec<6> a = free_dynamics(fixed, x, u, &Fx3, &Fu3);
    const VecX b = free_dynamics(dyn, VecX(x), VecX(u), &FxX, &FuX);
    CHECK(VecX(a) == b);
    CHECK(MatX(Fx3) == FxX);
    CHECK(MatX(Fu3) == FuX);
    free_dynamics_second_order(fixed, x, u, c, Hxx3, Hux3);
    free_dynamics_second_order(dyn, VecX(x), VecX(u), VecX(c), HxxX, HuxX);
    CHECK(MatX(Hxx3) == HxxX);
    CHECK(MatX(Hux3) == HuxX);
    // Contact dynamics and the impact on the paper's line (m = 1) and pinned (m = 2), the constraint count fixed
    // or run-time: Eigen's LLT and LDLT of the same fixed sizes; the Schur complement's products and M^-1 J_Phi^T
    // column by column for a run-time m may sum in another order, so within round-off (kRoundOff, relative).
    const Vec<3> theta = x.head<3>(), thetadot = x.tail<3>();
    const Vec2 tip = fixed.fingertip(theta);
    const auto sol1 = contact_dynamics(fixed, Constraint<1>::paper_surface(), x, u);
    const auto sol1x = contact_dynamics(dyn, Constraint<Dynamic>::paper_surface(), VecX(x), VecX(u));
    CHECK(close_rel(VecX(sol1.xdot), VecX(sol1x.xdot), kRoundOff));
    CHECK(close_rel(VecX(sol1.lambda), VecX(sol1x.lambda), kRoundOff));
    const auto sol2 = contact_dynamics(fixed, Constraint<2>::pinned(tip), x, u);
    const auto sol2x = contact_dynamics(dyn, Constraint<Dynamic>::pinned(tip), VecX(x), VecX(u));
    CHECK(close_rel(VecX(sol2.xdot), VecX(sol2x.xdot), kRoundOff));
    CHECK(close_rel(VecX(sol2.lambda), VecX(sol2x.lambda), kRoundOff));
    const auto im = apply_impact(fixed, Constraint<2>::pinned(tip), theta, thetadot, 0.3);
    const auto imx = apply_impact(dyn, Constraint<Dynamic>::pinned(tip), VecX(theta), VecX(thetadot), 0.3);
    REQUIRE(imx.ok);
    CHECK(close_rel(VecX(im.thetadot), VecX(imx.thetadot), kRoundOff));
    CHECK(close_rel(VecX(im.impulse), VecX(imx.impulse), kRoundOff));
    CHECK(std::abs(im.energy_loss - imx.energy_loss) <= kRoundOff * std::abs(im.energy_loss));
  }
  // The run-time-sized SpdFactor dispatches n <= 3 to loops over a compile-time size: as accurate.
  check_spd_factor<Dynamic>(2);
  check_spd_factor<Dynamic>(3);
}

TEST_CASE("SpdInverseMatchesADenseCholeskyAndRejectsNonPositiveDefinite") {
  check_spd_inverse<1>();
  check_spd_inverse<2>();
  check_spd_inverse<3>();
  // The selector: closed form for the paper's n = 3, the LDL^T beyond and for run-time sizes.
  static_assert(std::is_same_v<SmallSpdSolver<3>, SpdInverse<3>>);
  static_assert(std::is_same_v<SmallSpdSolver<4>, SpdFactor<4>>);
  static_assert(std::is_same_v<SmallSpdSolver<Dynamic>, SpdFactor<Dynamic>>);
}

TEST_CASE("SpdFactorSolvesAndInvertsLikeADenseCholesky") {
  check_spd_factor<3>(3);
  check_spd_factor<6>(6);
  check_spd_factor<12>(12);
  check_spd_factor<Dynamic>(1);
  check_spd_factor<Dynamic>(5);
}
