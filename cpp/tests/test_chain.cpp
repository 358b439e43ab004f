// Kinematics and dynamics of the chain against closed forms, finite differences and
// energy conservation.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/integrators.hpp"
#include "finger_lq/model/numdiff.hpp"
#include "finger_lq/model/sin_cos.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {

// Eqs. 40-51 of the paper, with the M11 correction of docs/reference_problem.md, written out by hand.
Mat<3, 3> paper_mass_matrix(const Vec<3>& q) {
  const double m1 = 0.05, m2 = 0.05, m3 = 0.03, l1 = 0.06, l2 = 0.06, l3 = 0.05;
  const double a1 = (m1 + m2 + m3) * l1 * l1, a2 = (m2 + m3) * l2 * l2, a3 = m3 * l3 * l3;
  const double a4 = (m2 + m3) * l1 * l2, a5 = m3 * l2 * l3, a6 = m3 * l1 * l3;
  const double c2 = std::cos(q[1]), c3 = std::cos(q[2]), c23 = std::cos(q[1] + q[2]);
  Mat<3, 3> M;
  M(2, 2) = a3;                                                       // eq. 45
  M(2, 1) = M(2, 2) + a5 * c3;                                        // eq. 44
  M(1, 1) = M(2, 2) + a2 + 2 * a5 * c3;                               // eq. 42
  M(2, 0) = M(2, 1) + a6 * c23;                                       // eq. 43
  M(1, 0) = M(1, 1) + a4 * c2 + a6 * c23;                             // eq. 41
  M(0, 0) = a1 + a2 + a3 + 2 * a4 * c2 + 2 * a5 * c3 + 2 * a6 * c23;  // eq. 40 corrected
  M(0, 1) = M(1, 0);
  M(0, 2) = M(2, 0);
  M(1, 2) = M(2, 1);
  return M;
}

// Eqs. 46-48.
Vec<3> paper_coriolis(const Vec<3>& q, const Vec<3>& w) {
  const double m2 = 0.05, m3 = 0.03, l1 = 0.06, l2 = 0.06, l3 = 0.05;
  const double a4 = (m2 + m3) * l1 * l2, a5 = m3 * l2 * l3, a6 = m3 * l1 * l3;
  const double s2 = std::sin(q[1]), s3 = std::sin(q[2]), s23 = std::sin(q[1] + q[2]);
  Vec<3> C;
  C[0] = a4 * s2 * (-w[1] * (2 * w[0] + w[1])) + a5 * s3 * (-w[2] * (2 * w[0] + 2 * w[1] + w[2])) +
         a6 * s23 * (-(w[1] + w[2]) * (2 * w[0] + w[1] + w[2]));
  C[1] = a4 * s2 * w[0] * w[0] + a5 * s3 * (-w[2] * (2 * w[0] + 2 * w[1] + w[2])) + a6 * s23 * w[0] * w[0];
  C[2] = a5 * s3 * (w[0] + w[1]) * (w[0] + w[1]) + a6 * s23 * w[0] * w[0];
  return C;
}

// A chain beyond the paper: centre-of-mass offsets, inertias and gravity all non-trivial.
ChainParams rich_params(int n) {
  ChainParams p = ChainParams::uniform(n);
  for (int i = 0; i < n; ++i) {
    p.masses[i] *= 1.0 + 0.3 * i;
    p.com_offsets[i] = p.lengths[i] * (0.4 + 0.1 * i / n);
    p.inertias[i] = p.masses[i] * p.lengths[i] * p.lengths[i] / 12.0;
  }
  p.gravity = Vec2(0.3, -9.81);
  return p;
}

}  // namespace

TEST_CASE("MassMatrixEqualsCorrectedPaperClosedForm") {
  const Chain<3> chain(ChainParams::paper());
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<3> q = random_vector(3, -M_PI, M_PI);
    CHECK(close_rel(chain.mass_matrix(q), paper_mass_matrix(q), kRoundOff));
  }
}

TEST_CASE("CoriolisEqualsPaperClosedForm") {
  const Chain<3> chain(ChainParams::paper());
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<3> q = random_vector(3, -M_PI, M_PI), w = random_vector(3, -10, 10);
    CHECK(close_rel(chain.coriolis(q, w), paper_coriolis(q, w), kRoundOff));
  }
}

TEST_CASE("MassMatrixIsSymmetricPositiveDefinite") {
  for (int n : {1, 3, 6, 12}) {
    const Chain<Dynamic> chain(rich_params(n));
    for (int trial = 0; trial < 20; ++trial) {
      const VecX q = random_vector(n, -M_PI, M_PI);
      const MatX M = chain.mass_matrix(q);
      CHECK((M - M.transpose()).cwiseAbs().maxCoeff() <= kRoundOff * M.cwiseAbs().maxCoeff());
      Eigen::SelfAdjointEigenSolver<MatX> es(M);
      CHECK(es.eigenvalues().minCoeff() > 0);
    }
  }
}

TEST_CASE("CoriolisEqualsChristoffelSymbolsOfMassMatrix") {
  // C_i = sum_jk Gamma_ijk qd_j qd_k, Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i),
  // with dM/dq by central differences (independent of the chain's Coriolis code).
  for (int n : {3, 6}) {
    const Chain<Dynamic> chain(rich_params(n));
    for (int trial = 0; trial < 5; ++trial) {
      const VecX q = random_vector(n, -M_PI, M_PI), w = random_vector(n, -5, 5);
      std::vector<MatX> dM(n);
      const double h = 1e-5;
      for (int k = 0; k < n; ++k) {
        VecX qp = q, qm = q;
        qp[k] += h;
        qm[k] -= h;
        dM[k] = (chain.mass_matrix(qp) - chain.mass_matrix(qm)) / (2 * h);
      }
      VecX C = VecX::Zero(n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k) C[i] += 0.5 * (dM[k](i, j) + dM[j](i, k) - dM[i](j, k)) * w[j] * w[k];
      CHECK(close_rel(chain.coriolis(q, w), C, kCentralDiff));
    }
  }
}

TEST_CASE("JacobianAndJdotMatchCentralDifferencesOfKinematics") {
  const Chain<Dynamic> chain(rich_params(4));
  for (int trial = 0; trial < 10; ++trial) {
    const VecX q = random_vector(4, -M_PI, M_PI), w = random_vector(4, -3, 3);
    const MatX J = chain.jacobian(q);
    const MatX Jfd = central_difference([&](const VecX& qq) { return VecX(chain.fingertip(qq)); }, q, 2);
    CHECK(close_rel(J, Jfd, kCentralDiff));
    CHECK(J != Jfd);  // the analytic path is not the numerical one
    // Jdot qd = d/ds [J(q + s qd) qd] at s = 0.
    const double h = 1e-5;
    const Vec2 jdq = (chain.jacobian(q + h * w) * w - chain.jacobian(q - h * w) * w) / (2 * h);
    CHECK(close_rel(chain.jacobian_dot_times_velocity(q, w), jdq, kCentralDiff));
    // The last joint position is the fingertip.
    CHECK(close_rel(chain.joint_positions(q).col(4), chain.fingertip(q), kRoundOff));
  }
}

TEST_CASE("InverseDynamicsInvertsForwardDynamics") {
  const Chain<Dynamic> chain(rich_params(5));
  const VecX x = random_vector(10, -2, 2), u = random_vector(5, -0.1, 0.1);
  const VecX xdot = free_dynamics(chain, x, u);
  CHECK(close_rel(chain.inverse_dynamics(x.head(5), x.tail(5), xdot.tail(5)), u, kRoundOff * 100));
}

TEST_CASE("GravityIsGradientOfPotential") {
  const Chain<Dynamic> chain(rich_params(4));
  const VecX q = random_vector(4, -M_PI, M_PI);
  const MatX dV =
      central_difference([&](const VecX& qq) { return VecX::Constant(1, chain.potential_energy(qq)); }, q, 1);
  CHECK(close_rel(chain.gravity(q), VecX(dV.transpose()), kCentralDiff));
}

TEST_CASE("ZeroTorqueEnergyDriftShrinksAtFourthOrder") {
  // RK4 has global error O(dt^4): halving dt divides the largest energy drift over the run by
  // about 16. We accept 16 +- 25%: the ratio approaches 16 only asymptotically. The steps are
  // chosen so that the drift (1e-12 .. 1e-10 relative) stays well above round-off (1e-16).
  // The paper's finger, a 6-link chain, and a 4-link chain with gravity, offsets and inertias
  // (with gravity the chain is a stiff pendulum, sqrt(g/l) ~ 20 rad/s, so its steps are smaller).
  struct Case {
    int n;
    ChainParams params;
    double dt;
  };
  for (const Case& c :
       {Case{3, ChainParams::paper(), 4e-3}, Case{6, ChainParams::uniform(6), 4e-3}, Case{4, rich_params(4), 5e-4}}) {
    const int n = c.n;
    const Chain<Dynamic> chain(c.params);
    VecX x0(2 * n);
    for (int i = 0; i < n; ++i) {
      x0[i] = 0.3 + 0.2 * i;
      x0[n + i] = (i % 2) ? -1.0 : 1.5;
    }
    const VecX u = VecX::Zero(n);
    auto energy = [&](const VecX& x) {
      return chain.kinetic_energy(x.head(n), x.tail(n)) + chain.potential_energy(x.head(n));
    };
    const double scale = chain.kinetic_energy(x0.head(n), x0.tail(n)) + std::abs(chain.potential_energy(x0.head(n)));
    auto drift = [&](double dt) {
      VecX x = x0;
      double worst = 0;
      const int steps = static_cast<int>(std::lround(0.5 / dt));
      for (int k = 0; k < steps; ++k) {
        x = rk4_step([&](const VecX& s) { return free_dynamics(chain, s, u); }, x, dt);
        worst = std::max(worst, std::abs(energy(x) - energy(x0)) / scale);
      }
      return worst;
    };
    const double d1 = drift(c.dt), d2 = drift(c.dt / 2);
    INFO("n = " << n << ", drift " << d1 << " -> " << d2);
    CHECK(d2 > 1e-14);
    CHECK(d1 / d2 == doctest::Approx(16).epsilon(0.25));
  }
}

// The link angles' sincos (model/sin_cos.hpp) against libm's sin and cos, which glibc rounds to within an ulp.
// Bound: Cephes documents a peak relative error of 2.2e-16 (one eps) for |x| <= 1.07e9, so two eps relative is one
// eps of the method plus one of libm's rounding. Near a zero of sin or cos away from x = 0 the relative error is the
// reduction's absolute error over a tiny value: z = ((|x| - y DP1) - y DP2) - y DP3 is exact but for the rounding of
// y DP3 (DP3 = 2.7e-15, y ~ 4|x|/pi), at most eps/2 of it, which the bound adds. Beyond 2^30, and for NaN and
// infinities, it must be libm's values exactly.
TEST_CASE("TheLinkAnglesSinCosMatchesLibmToTwoUlp") {
  const double eps = std::numeric_limits<double>::epsilon();
  auto check = [&](double x) {
    double s = 0, c = 0;
    detail::sin_cos(x, s, c);
    const double s_ref = std::sin(x), c_ref = std::cos(x);
    const double reduction = eps * 2.7e-15 * (std::abs(x) * 4 / M_PI + 1);
    INFO("x = " << x);
    CHECK(std::abs(s - s_ref) <= 2 * eps * std::abs(s_ref) + reduction);
    CHECK(std::abs(c - c_ref) <= 2 * eps * std::abs(c_ref) + reduction);
  };
  std::mt19937_64 rng(7);
  for (double range : {1.0, 10.0, 1e3, 1e6}) {
    std::uniform_real_distribution<double> d(-range, range);
    for (int i = 0; i < 20000; ++i) check(d(rng));
  }
  // The octant boundaries k pi/4 (where the polynomials swap and the signs flip) and their neighbours in ulps.
  for (int k = -64; k <= 64; ++k) {
    double x = k * std::atan(1.0);
    for (int u = 0; u < 3; ++u) x = std::nextafter(x, -1e300);
    for (int u = 0; u < 7; ++u, x = std::nextafter(x, 1e300)) check(x);
  }
  for (double x : {0.0, -0.0, 1e-300, -1e-300, 4.9e-324, 1e-8, 1.073741824e9}) check(x);
  double s = 1, c = 1;
  detail::sin_cos(-0.0, s, c);
  CHECK(std::signbit(s));  // sin(-0) = -0, as libm
  const double inf = std::numeric_limits<double>::infinity();
  for (double x : {1.1e9, -3e12, 1e300, inf, -inf, std::numeric_limits<double>::quiet_NaN()}) {
    detail::sin_cos(x, s, c);
    const double s_ref = std::sin(x), c_ref = std::cos(x);
    CHECK((s == s_ref || (std::isnan(s) && std::isnan(s_ref))));
    CHECK((c == c_ref || (std::isnan(c) && std::isnan(c_ref))));
  }
}
