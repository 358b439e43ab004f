// The free-phase surface-clearance penalty (surface_clearance.hpp) and the iLQR with a running
// penalty: its derivatives against central differences, the solver's cost and stationarity against
// the test's own rollout and adjoint, and the planned swing of the paper's task staying off the surface; the
// clearance as a constraint (clearance_lagrangian.hpp): the margin kept to its tolerance, a KKT point by the
// test's own adjoint, inner solves that never increase their cost, settings validated.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "finger_lq/control/clearance_lagrangian.hpp"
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
  double gradient(const std::vector<Vec<3>>& u, double* scale, std::vector<Vec<3>>* grad = nullptr) const {
    std::vector<Vec<6>> xs;
    total(u, &xs);
    Vec<6> p = xs[N] - target;
    double gmax = 0, s = 0;
    if (grad) grad->assign(N, Vec<3>::Zero());
    for (int k = N - 1; k >= 0; --k) {
      Mat<6, 6> Fx;
      Mat<6, 3> Fu;
      free_dynamics(chain, xs[k], u[k], &Fx, &Fu);
      const Vec<3> a = dt * r * u[k], b = dt * Fu.transpose() * p;
      s = std::max({s, a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>()});
      gmax = std::max(gmax, (a + b).lpNorm<Eigen::Infinity>());
      if (grad) (*grad)[k] = a + b;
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
  std::vector<Vec<3>> grad;
  const double g = S.P.gradient(r.u, &scale, &grad);
  MESSAGE("independent |dJ/du|_inf " << g << ", scale " << scale);
  // Stationarity. Not |dJ/du| against its scale, as for the unpenalised free phase (test_ilqr.cpp): at this
  // optimum many nodes sit within nanometres of the penalty's kink, where the curvature w |dPhi/dtheta|^2 dt
  // ~ 0.1 is 1e6 times the effort's dt r, so a gradient of 1e-2 of its scale there is worth less than the
  // solver's cost_tolerance (1e-15 J), and whether the last such step is taken is decided by round-off
  // (measured: relative |dJ/du| 1.5e-5 and 7.5e-3 for two summation orders of the same backward pass,
  // test_ilqr's TheBlockBackwardPassFollowsTheDenseOne; the same iterations and the same cost to 2e-14).
  // Instead: no nearby start does better. Solves warm-started from the result with random perturbations
  // of 1e-3 of |u| (measured by the test's own rollout) end no lower than 1e-12 J below it, while a stop
  // that was early by 1e-4 J (the iterate after 30 iterations) is found out by 1e-4 J.
  CHECK(g <= scale);  // the terms that cancel do cancel, to within their size
  double umax = 0;
  for (const auto& uk : r.u) umax = std::max(umax, uk.cwiseAbs().maxCoeff());
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<Vec<3>> u = r.u;
    for (auto& uk : u) uk += 1e-3 * umax * Vec<3>(random_vector(3, -1, 1));
    Ilqr<3> again(S.P.model, S.P.cost, S.P.dt, S.P.N);
    again.set_running_penalty(&S.P.penalty);
    const auto& q = again.solve(S.P.x0, u);
    INFO("re-solve " << trial << ": " << q.brief_report());
    CHECK(q.status == IlqrStatus::Converged);
    CHECK(S.P.total(q.u) >= r.cost * (1 - 1e-12));
  }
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

// ---- The clearance as a constraint: the augmented Lagrangian (clearance_lagrangian.hpp) on the paper's task
// (margin 0.5 mm, ramp 0.15 s, as apps/paper.yaml).
namespace {
struct ConstrainedFreePhase {
  PenalisedFreePhase P;  // the finger, the cost, the test's own Phi and rollout
  SurfaceClearanceSettings clearance{1e3, 5e-4, 0.15};
  ClearanceLagrangianSettings settings;  // the defaults: tolerance 1e-8 m
  ClearanceLagrangian<3, 1> al{P.chain, P.surface, clearance, settings, P.dt, P.N};
  // Written from the formula c_k = Phi + margin_k, not from the class.
  double c(const Vec<6>& x, int k) const { return P.phi(x) + 5e-4 * std::min(1.0, (P.N - k) * P.dt / 0.15); }
  Vec<3> dc_dtheta(const Vec<6>& x) const {  // d p_x / d theta_i = -sum_{j >= i} l_j sin(theta_1 + ... + theta_j)
    const double l[3] = {0.06, 0.06, 0.05};
    Vec<3> d = Vec<3>::Zero();
    double ph = 0, sn[3];
    for (int j = 0; j < 3; ++j) ph += x[j], sn[j] = std::sin(ph);
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) d[i] -= l[j] * sn[j];
    return d;
  }
};

struct ConstrainedSolve {
  ConstrainedFreePhase F;
  IlqrResult<6, 3> plan;
  ClearanceLagrangianOutcome outcome;
  std::vector<std::vector<double>> histories;  // every inner solve's cost history
  double cost53 = 0;                           // eq. 53 at the plan
  ConstrainedSolve() {
    Ilqr<3> solver(F.P.model, F.P.cost, F.P.dt, F.P.N);
    solver.set_running_penalty(&F.al);
    outcome = solve_with_clearance(solver, F.al, F.P.x0, [&](const IlqrResult<6, 3>& r, const ClearanceLagrangianOutcome&) {
      histories.push_back(r.cost_history);
    });
    plan = solver.result();
    solver.set_running_penalty(nullptr);
    cost53 = solver.total_cost(plan.x, plan.u);
  }
};
const ConstrainedSolve& constrained() {
  static const ConstrainedSolve s;
  return s;
}
}  // namespace

TEST_CASE("AugmentedLagrangianKeepsTheMarginToItsTolerance") {
  const ConstrainedSolve& S = constrained();
  const auto& o = S.outcome;
  MESSAGE("augmented Lagrangian: " << o.inner_iterations << " inner iterations in " << o.inner_solves
                                   << " solves, max c " << o.max_violation << " m, rho " << o.penalty
                                   << ", J " << S.cost53);
  REQUIRE(o.satisfied);
  CHECK(o.last_status == IlqrStatus::Converged);
  // The outer loop stops only once max_k c_k <= tolerance (1e-8 m); the test's own c_k agrees with the class's to
  // round-off of a fingertip position (~1e-17 m), so 1e-8 m holds for it too.
  double worst = -1;
  for (int k = 0; k < S.F.P.N; ++k) worst = std::max(worst, S.F.c(S.plan.x[k], k));
  CHECK(worst <= S.F.settings.tolerance);
  CHECK(worst == doctest::Approx(o.max_violation).epsilon(1e-6));
  // And the swing is no longer the penalty's: that one passes the margin by ~0.6 um (solved() above, w = 1e4 and
  // margin 1 mm, is another problem; the paper task's penalty leaves 6.4e-7 m: BENCHMARKS.md). Here, the touch
  // point sits on the margin: the worst node within the tolerance of 0 from below or above.
  CHECK(worst >= -S.F.settings.tolerance);
  // The last inner solve ended at the solver's own tolerances (tight), on target to 1 mdeg.
  for (int i = 0; i < 3; ++i) CHECK(std::abs(S.plan.x.back()[i] - S.F.P.target[i]) / deg <= 1e-3);
}

TEST_CASE("AugmentedLagrangianPlanIsAKktPointOfTheConstrainedProblem") {
  const ConstrainedSolve& S = constrained();
  const ConstrainedFreePhase& F = S.F;
  const auto& x = S.plan.x;
  const int N = F.P.N;
  const double rho = F.al.penalty(), tol = F.settings.tolerance;
  // The multipliers of min J s.t. c_k <= 0 at the plan, per second: nu_k = max(0, lambda_k + rho c_k) (the last
  // inner solve's stationarity holds with these; the discrete ones are dt nu_k). Non-negative by construction.
  std::vector<double> nu(N);
  int active = 0;
  double band = 0;
  for (int k = 0; k < N; ++k) {
    nu[k] = std::max(0.0, F.al.multipliers()[k] + rho * F.c(x[k], k));
    CHECK(nu[k] >= 0);
    if (nu[k] > 0) {
      ++active;
      band = std::max(band, F.al.multipliers()[k] / rho);
      // Complementarity: nu_k > 0 only where lambda_k + rho c_k > 0, i.e. c_k > -lambda_k / rho; checked below
      // that this band is inside the tolerance, so a multiplier is positive only where the constraint is active.
      CHECK(F.c(x[k], k) > -F.al.multipliers()[k] / rho);
      CHECK(std::abs(F.c(x[k], k)) <= tol);
    }
  }
  MESSAGE("active nodes " << active << ", lambda / rho band " << band << " m");
  CHECK(active >= 1);  // the touch point: the constraint matters (eq. 53 alone passes 2.3 mm through)
  CHECK(band <= tol);
  // Stationarity with the test's own adjoint: p_N = x_N - x*, p_k = (I + dt F_x)^T p_{k+1} + dt nu_k grad c_k;
  // dL/du_k = dt r u_k + dt F_u^T p_{k+1}.
  Vec<6> p = x[N] - F.P.target;
  double gmax = 0, scale = 0;
  for (int k = N - 1; k >= 0; --k) {
    Mat<6, 6> Fx;
    Mat<6, 3> Fu;
    free_dynamics(F.P.chain, x[k], S.plan.u[k], &Fx, &Fu);
    const Vec<3> a = F.P.dt * F.P.r * S.plan.u[k], b = F.P.dt * Fu.transpose() * p;
    scale = std::max({scale, a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>()});
    gmax = std::max(gmax, (a + b).lpNorm<Eigen::Infinity>());
    p = p + F.P.dt * Fx.transpose() * p;
    p.head<3>() += F.P.dt * nu[k] * F.dc_dtheta(x[k]);
  }
  INFO("independent |dL/du|_inf " << gmax << ", scale " << scale);
  // As for the penalised solve above: the costate is known to ~1e-5 relative at this optimum; 1e-3 is 100x that.
  CHECK(gmax <= 1e-3 * scale);
  // Without the multipliers the plan is not stationary for J alone: the constraint is doing work.
  Vec<6> q = x[N] - F.P.target;
  double g0 = 0;
  for (int k = N - 1; k >= 0; --k) {
    Mat<6, 6> Fx;
    Mat<6, 3> Fu;
    free_dynamics(F.P.chain, x[k], S.plan.u[k], &Fx, &Fu);
    g0 = std::max(g0, (F.P.dt * F.P.r * S.plan.u[k] + F.P.dt * Fu.transpose() * q).lpNorm<Eigen::Infinity>());
    q = q + F.P.dt * Fx.transpose() * q;
  }
  CHECK(g0 > 10 * gmax);
}

TEST_CASE("AugmentedLagrangianInnerSolvesNeverIncreaseTheirCost") {
  const ConstrainedSolve& S = constrained();
  REQUIRE(S.histories.size() == static_cast<std::size_t>(S.outcome.inner_solves));
  // Robust mode's line search accepts only steps with J_new <= J: exact, not a tolerance.
  for (const auto& h : S.histories)
    for (std::size_t i = 1; i < h.size(); ++i) CHECK(h[i] <= h[i - 1]);
  // The constrained optimum costs more than the penalty's (which passes the margin) and more than eq. 53's own
  // optimum (2.3 mm through the surface), but not much: 1.0721e-9 against 1.0715e-9 and 1.0673e-9 (BENCHMARKS.md).
  PenalisedFreePhase P;
  Ilqr<3> unconstrained(P.model, P.cost, P.dt, P.N);
  const double J_free = unconstrained.solve(P.x0).cost;
  CHECK(S.cost53 > J_free);
  CHECK(S.cost53 < 1.01 * J_free);
}

TEST_CASE("StifferPenaltiesConvergeToTheLagrangianPlan") {
  // An independent solve: the penalty of surface_clearance.hpp with a growing weight w. Its optimum violates the
  // margin by s = nu / w at the touch point (the penalty's force w s stands in for the multiplier nu), so the
  // plan approaches the constrained one at the rate 1/w, and w times the violation is the multiplier itself.
  const ConstrainedSolve& S = constrained();
  const ConstrainedFreePhase& F = S.F;
  double nu_max = 0, u_max = 0;
  for (int k = 0; k < F.P.N; ++k) {
    nu_max = std::max(nu_max, std::max(0.0, F.al.multipliers()[k] + F.al.penalty() * F.c(S.plan.x[k], k)));
    u_max = std::max(u_max, S.plan.u[k].lpNorm<Eigen::Infinity>());
  }
  double du[2] = {0, 0};
  const double w[2] = {1e5, 1e6};
  for (int i = 0; i < 2; ++i) {
    const SurfaceClearance<3, 1> pen(F.P.chain, F.P.surface, SurfaceClearanceSettings{w[i], 5e-4, 0.15}, F.P.dt,
                                     F.P.N);
    Ilqr<3> solver(F.P.model, F.P.cost, F.P.dt, F.P.N);
    solver.set_running_penalty(&pen);
    const auto& r = solver.solve(F.P.x0);
    REQUIRE(r.converged());
    double worst = -1;
    for (int k = 0; k < F.P.N; ++k) {
      worst = std::max(worst, F.c(r.x[k], k));
      du[i] = std::max(du[i], (r.u[k] - S.plan.u[k]).lpNorm<Eigen::Infinity>());
    }
    MESSAGE("penalty w = " << w[i] << ": " << r.iterations << " iterations, max c " << worst << " m, w max c "
                           << w[i] * worst << " against nu " << nu_max << ", max |u - u_AL| " << du[i]);
    // w s = nu to first order in 1/w: measured 1.681e-3 and 1.690e-3 against 1.691e-3; 2 % covers the O(1/w) term.
    CHECK(w[i] * worst == doctest::Approx(nu_max).epsilon(0.02));
  }
  // The controls converge at the rate 1/w (measured ratio 0.100): ten times the weight, a tenth of the gap, to 20 %.
  CHECK(du[1] / du[0] == doctest::Approx(0.1).epsilon(0.2));
  CHECK(du[1] <= 1e-3 * u_max);  // measured 3.9e-6 of 1.07e-2 N m
}

namespace {
// The clearance terms skip the fingertip where clearance_bound.hpp's bound proves them zero. The states they are
// checked at: random ones around a solved plan, every 7th node and every node `always(k)` picks, from 1e-9 rad
// (inside the bound) to 0.3 rad (through the surface) away, in an order that reuses the terms' memory (a state
// close to the last exact one, then far, then close again). `check(x, k)` returns whether the term was active.
template <class Always, class Check>
std::pair<int, int> around_plan(const std::vector<Vec<6>>& plan, int N, Always always, Check check) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> unit(-1, 1);
  int active = 0, checked = 0;
  for (int k = 0; k < N; ++k) {
    if (k % 7 != 0 && !always(k)) continue;
    for (const double scale : {0.0, 1e-9, 1e-6, 1e-3, 1e-9, 3e-2, 0.3, 1e-6}) {
      Vec<6> x = plan[k];
      for (int j = 0; j < 3; ++j) x[j] += scale * unit(gen);
      active += check(x, k);
      ++checked;
    }
  }
  return {active, checked};
}
}  // namespace

TEST_CASE("AugmentedLagrangianTermSkipsItsTrigonometryOnlyWhereItIsZero") {
  // Against the formula, with the term's multipliers and rho as the solve left them (> 0 at the touch point and
  // the last steps: those nodes are always checked). value: the same expression with the exact c_k (constraint()
  // never skips), so equal to the bit; accumulate: the test's own closed-form dc/dtheta, to 1e-12 relative (the
  // two gradients' round-off, ~1e-16 of terms of 0.1 m), and exactly nothing added where m = 0.
  const ConstrainedSolve& S = constrained();
  const ConstrainedFreePhase& F = S.F;
  ClearanceLagrangian<3, 1> al = F.al;
  const double rho = al.penalty();
  int with_multiplier = 0;
  for (int k = 0; k < F.P.N; ++k) with_multiplier += al.multipliers()[k] > 0;
  const auto [active, checked] = around_plan(
      S.plan.x, F.P.N, [&](int k) { return al.multipliers()[k] > 0; },
      [&](const Vec<6>& x, int k) {
        const double l = al.multipliers()[k];
        const double m = std::max(0.0, l + rho * al.constraint(x, k));
        CHECK(al.value(x, k) == (m * m - l * l) / (2 * rho));
        Vec<6> g = Vec<6>::Zero();
        Mat<6, 6> H = Mat<6, 6>::Zero();
        al.accumulate(x, k, 0.5, g, H);
        const double m_own = std::max(0.0, l + rho * F.c(x, k));
        if (m == 0 && m_own == 0) {
          CHECK(g.isZero(0));
          CHECK(H.isZero(0));
          return false;
        }
        const Vec<3> d = F.dc_dtheta(x);
        CHECK((g.head<3>() - 0.5 * m_own * d).norm() <= 1e-12 * std::max(1e-30, 0.5 * m_own * d.norm()));
        CHECK((H.topLeftCorner<3, 3>() - 0.5 * rho * d * d.transpose()).norm() <= 1e-12 * 0.5 * rho * d.squaredNorm());
        return true;
      });
  MESSAGE(checked << " states, " << active << " with the term active, " << with_multiplier << " nodes with lambda > 0");
  CHECK(with_multiplier > 0);
  CHECK(active > 0);
  CHECK(active < checked);
}

TEST_CASE("ClearancePenaltySkipsItsTrigonometryOnlyWhereItIsZero") {
  // The penalty (w = 1e4, margin 1 mm) around its own solved plan, whose touch nodes sit within nanometres of the
  // kink (always checked: the nodes with Phi + margin_k > -1e-6 m). value: the same expression with the exact
  // violation() (which never skips), so equal to the bit, and the test's own pen() to kRoundOff (its Phi is
  // chain.fingertip's x, the class's normal p - offset: equal to round-off); accumulate against the closed form
  // dpen_dx to kRoundOff, and nothing added where the violation is 0.
  const Solved& S = solved();
  const PenalisedFreePhase& P = S.P;
  SurfaceClearance<3, 1> pen = P.penalty;
  const auto [active, checked] = around_plan(
      S.robust.x, P.N, [&](int k) { return P.phi(S.robust.x[k]) + P.margin(k) > -1e-6; },
      [&](const Vec<6>& x, int k) {
        const double s_own = std::max(0.0, P.phi(x) + P.margin(k));
        Vec<6> g = Vec<6>::Zero();
        Mat<6, 6> H = Mat<6, 6>::Zero();
        const double v = pen.value(x, k);
        pen.accumulate(x, k, 1.0, g, H);
        const double sv = pen.violation(x, k);  // never skips
        CHECK(v == 0.5 * pen.settings().weight * sv * sv);  // the same expression: to the bit
        if (sv == 0) {
          CHECK(g.isZero(0));
          CHECK(H.isZero(0));
          return false;
        }
        CHECK(v == doctest::Approx(P.pen(x, k)).epsilon(kRoundOff));
        if (s_own > 0) CHECK(close_rel(g, P.dpen_dx(x, k), kRoundOff));
        return true;
      });
  MESSAGE(checked << " states, " << active << " with the penalty active");
  CHECK(active > 0);
  CHECK(active < checked);
}

TEST_CASE("AugmentedLagrangianSettingsAreValidated") {
  ConstrainedFreePhase F;
  const auto make = [&](ClearanceLagrangianSettings s) {
    return ClearanceLagrangian<3, 1>(F.P.chain, F.P.surface, F.clearance, s, F.P.dt, F.P.N);
  };
  ClearanceLagrangianSettings s;
  s.tolerance = 0;
  CHECK_THROWS_WITH_AS(make(s), doctest::Contains("free_phase.clearance_tolerance"), InvalidArgument);
  s = {};
  s.tolerance = NAN;
  CHECK_THROWS_WITH_AS(make(s), doctest::Contains("free_phase.clearance_tolerance"), InvalidArgument);
  s = {};
  s.penalty_factor = 1;
  CHECK_THROWS_WITH_AS(make(s), doctest::Contains("penalty_factor"), InvalidArgument);
  s = {};
  s.shrink = 1;
  CHECK_THROWS_WITH_AS(make(s), doctest::Contains("shrink"), InvalidArgument);
  s = {};
  s.penalty_init = -1;
  CHECK_THROWS_WITH_AS(make(s), doctest::Contains("penalty_init"), InvalidArgument);
}
