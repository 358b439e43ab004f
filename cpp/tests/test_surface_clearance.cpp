// The free-phase surface-clearance penalty (surface_clearance.hpp) and the iLQR with a running
// penalty: its derivatives against central differences, the solver's cost and stationarity against
// the test's own rollout and adjoint, and the planned swing of the paper's task staying off the surface.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {
const double deg = M_PI / 180.0;

struct PenalisedFreePhase {
  Chain<3> chain{ChainParams::paper()};
  Constraint<1> surface = Constraint<1>::paper_surface();
  EulerChainModel<3> model{chain};
  Vec<6> x0 = (Vec<6>() << 78.41 * deg, 28.04 * deg, 28.09 * deg, 0, 0, 0).finished();
  Vec<6> target = (Vec<6>() << 60 * deg, 30 * deg, std::acos(-0.6) - M_PI / 2, 0, 0, 0).finished();
  double dt = 1e-3, r = 1e-4;
  int N = 500;
  SurfaceClearanceSettings settings{1e4, 1e-3, 0.15};
  QuadraticCost<6, 3> cost = QuadraticCost<6, 3>::terminal_and_effort(target, r);
  SurfaceClearance<3, 1> penalty{chain, surface, settings, dt, N};

  // The test's own pieces, written from the formula in surface_clearance.hpp, not from its code.
  double phi(const Vec<6>& x) const {
    const Vec<3> th = x.head<3>();
    return chain.fingertip(th).x();  // Phi = p_x for the paper's surface
  }
  double margin(int k) const { return 1e-3 * std::min(1.0, (N - k) * dt / 0.15); }
  double pen(const Vec<6>& x, int k) const {
    const double s = std::max(0.0, phi(x) + margin(k));
    return 0.5 * 1e4 * s * s;
  }
  double total(const std::vector<Vec<3>>& u, std::vector<Vec<6>>* xs = nullptr) const {
    Vec<6> x = x0;
    double J = 0;
    if (xs) xs->assign(1, x);
    for (int k = 0; k < N; ++k) {
      J += 0.5 * dt * r * u[k].squaredNorm() + dt * pen(x, k);
      x = x + dt * free_dynamics(chain, x, u[k]);
      if (xs) xs->push_back(x);
    }
    return J + 0.5 * (x - target).squaredNorm();
  }
  // d pen / dx in closed form: d p_x / d theta_i = -sum_{j >= i} l_j sin(phi_j), phi_j = theta_1 + ... + theta_j.
  // (Differences would straddle the penalty's kink: at the optimum many nodes sit within nanometres of it.)
  Vec<6> dpen_dx(const Vec<6>& x, int k) const {
    const double s = std::max(0.0, phi(x) + margin(k));
    const double l[3] = {0.06, 0.06, 0.05};
    Vec<6> d = Vec<6>::Zero();
    double ph = 0, sn[3];
    for (int j = 0; j < 3; ++j) ph += x[j], sn[j] = std::sin(ph);
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) d[i] -= 1e4 * s * l[j] * sn[j];
    return d;
  }
  // Adjoint: p_N = x_N - x*, p_k = (I + dt F_x)^T p_{k+1} + dt dpen/dx(x_k). Returns max |dJ/du_k| and the scale
  // max(|dt r u_k|, |dt F_u^T p|) of the terms that cancel at a stationary point.
  double gradient(const std::vector<Vec<3>>& u, double* scale) const {
    std::vector<Vec<6>> xs;
    total(u, &xs);
    Vec<6> p = xs[N] - target;
    double gmax = 0, s = 0;
    for (int k = N - 1; k >= 0; --k) {
      Mat<6, 6> Fx;
      Mat<6, 3> Fu;
      free_dynamics(chain, xs[k], u[k], &Fx, &Fu);
      const Vec<3> a = dt * r * u[k], b = dt * Fu.transpose() * p;
      s = std::max({s, a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>()});
      gmax = std::max(gmax, (a + b).lpNorm<Eigen::Infinity>());
      p = p + dt * Fx.transpose() * p + dt * dpen_dx(xs[k], k);
    }
    *scale = s;
    return gmax;
  }
};

struct Solved {
  PenalisedFreePhase P;
  IlqrResult<6, 3> robust, paper_mode;
  Solved() {
    for (IlqrMode m : {IlqrMode::Robust, IlqrMode::Paper}) {
      IlqrSettings s;
      s.mode = m;
      Ilqr<3> solver(P.model, P.cost, P.dt, P.N, s);
      solver.set_running_penalty(&P.penalty);
      (m == IlqrMode::Robust ? robust : paper_mode) = solver.solve(P.x0);
    }
  }
};
const Solved& solved() {
  static const Solved s;
  return s;
}
}  // namespace

TEST_CASE("ClearanceGradientAndHessianMatchCentralDifferences") {
  PenalisedFreePhase P;
  // States on both sides of the active set: the fingertip 2 mm through the surface, and well clear of it.
  for (double push : {0.0, -10.0 * deg, 8.0 * deg}) {
    Vec<6> x = P.target;
    x[0] += push;
    x.tail<3>() = random_vector(3, -1, 1);
    for (int k : {0, 420, 499}) {
      Vec<6> g = Vec<6>::Zero();
      Mat<6, 6> H = Mat<6, 6>::Zero();
      P.penalty.accumulate(x, k, 1.0, g, H);
      CHECK(P.penalty.value(x, k) == doctest::Approx(P.pen(x, k)).epsilon(kRoundOff));
      for (int i = 0; i < 6; ++i) {
        const double h = 1e-6;
        Vec<6> xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        const double fd = (P.penalty.value(xp, k) - P.penalty.value(xm, k)) / (2 * h);
        INFO("push " << push << ", k " << k << ", i " << i << ": " << g[i] << " vs " << fd);
        // The penalty is quadratic in Phi, Phi is smooth in theta: central differences are exact to
        // O(h^2 * w * |Phi'''|) ~ 1e-8 of a gradient of O(w * s * |J|) ~ 1; 1e-6 absolute plus relative.
        CHECK(std::abs(g[i] - fd) <= 1e-6 * (1 + std::abs(fd)));
      }
      // Gauss-Newton Hessian: symmetric positive semi-definite, zero where the penalty is inactive.
      CHECK((H - H.transpose()).norm() == 0);  // built as v v^T: exactly symmetric
      if (P.penalty.violation(x, k) > 0) CHECK(close_rel(g, P.dpen_dx(x, k), kRoundOff));  // the closed form
      const Eigen::SelfAdjointEigenSolver<Mat<6, 6>> es(H);
      CHECK(es.eigenvalues().minCoeff() >= -1e-12 * std::max(1.0, es.eigenvalues().maxCoeff()));
      if (P.penalty.violation(x, k) == 0) CHECK(H.norm() == 0);
    }
  }
}

TEST_CASE("PenalisedIlqrReachesAStationaryPointOfThePenalisedCost") {
  const Solved& S = solved();
  const auto& r = S.robust;
  INFO(r.brief_report());
  REQUIRE(r.status == IlqrStatus::Converged);
  // The solver's cost equals the test's own rollout of the same controls (round-off over 500 steps).
  CHECK(S.P.total(r.u) == doctest::Approx(r.cost).epsilon(1e-12));
  double scale = 0;
  const double g = S.P.gradient(r.u, &scale);
  INFO("independent |dJ/du|_inf " << g << ", scale " << scale);
  // As for the unpenalised free phase (test_ilqr.cpp): the costate is known to ~1e-5 relative at this
  // optimum; 1e-3 is 100x that floor.
  CHECK(g <= 1e-3 * scale);
  // Robust mode never increases the cost.
  for (std::size_t i = 1; i < r.cost_history.size(); ++i) CHECK(r.cost_history[i] <= r.cost_history[i - 1]);
}

TEST_CASE("PlannedSwingStaysOffTheSurfaceAndEndsOnTarget") {
  const Solved& S = solved();
  const auto& r = S.robust;
  double max_phi = -1;
  int worst = 0;
  for (int k = 0; k < S.P.N; ++k)
    if (S.P.phi(r.x[k]) > max_phi) max_phi = S.P.phi(r.x[k]), worst = k;
  INFO("max Phi of the plan " << max_phi << " m at step " << worst << ", cost " << r.cost);
  // Without the penalty the optimum passes ~2.3 mm through the surface (test below); with it the residual
  // violation of the margin is s ~ (benefit of violating) / w, which keeps the plan on the free side before
  // the end. 0 is the physical requirement, not a tolerance.
  CHECK(max_phi < 0);
  for (int i = 0; i < 3; ++i) CHECK(std::abs(r.x.back()[i] - S.P.target[i]) / deg <= 1e-3);  // on target to 1 mdeg
  // Paper mode (Theorem 1 literally, eqs. 10-16) on the same penalised cost gets there too.
  const auto& p = S.paper_mode;
  MESSAGE("penalised robust: " << r.brief_report() << "; paper: " << p.brief_report());
  // It converges (509 iterations with the defaults); the same optimum to 1e-3 relative cost (its relative
  // gradient stops at ~3e-4, so the cost agrees to about the square of that, well inside 1e-3).
  CHECK(p.status == IlqrStatus::Converged);
  CHECK(p.cost == doctest::Approx(r.cost).epsilon(1e-3));
}

TEST_CASE("WithoutThePenaltyThePaperOptimumPassesThroughTheSurface") {
  // Why the penalty exists: eq. 53 alone plans a swing through the surface.
  PenalisedFreePhase P;
  Ilqr<3> solver(P.model, P.cost, P.dt, P.N);
  const auto& r = solver.solve(P.x0);
  REQUIRE(r.status == IlqrStatus::Converged);
  double max_phi = -1;
  for (int k = 0; k < P.N; ++k) max_phi = std::max(max_phi, P.phi(r.x[k]));
  MESSAGE("eq. 53 alone: max Phi of the plan " << max_phi * 1e3 << " mm");
  CHECK(max_phi > 1e-3);
}

TEST_CASE("ClearanceSettingsAreValidated") {
  PenalisedFreePhase P;
  for (auto bad : {SurfaceClearanceSettings{-1, 1e-3, 0.1}, SurfaceClearanceSettings{1, -1e-3, 0.1},
                   SurfaceClearanceSettings{1, 1e-3, 0}, SurfaceClearanceSettings{NAN, 1e-3, 0.1}}) {
    const auto make = [&] { return SurfaceClearance<3, 1>(P.chain, P.surface, bad, P.dt, P.N); };
    CHECK_THROWS_AS(make(), InvalidArgument);
  }
  const auto bad_ramp = [&] { return SurfaceClearance<3, 1>(P.chain, P.surface, {1, 1e-3, -2}, P.dt, P.N); };
  CHECK_THROWS_WITH_AS(bad_ramp(), doctest::Contains("clearance_ramp"), InvalidArgument);
}
