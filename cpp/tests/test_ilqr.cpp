// Free-motion iLQR (Theorem 1, eqs. 6-16) and its robust / DDP variants: one iteration on a
// linear-quadratic problem against a dense KKT solve, the paper's free phase against an
// independent adjoint gradient, monotone cost, the feedback policy, box bounds, bad input.
#include <Eigen/LU>
#include <cmath>
#include <string>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {
const double deg = M_PI / 180.0;

// The reference free phase of docs/reference_problem.md.
struct PaperFreePhase {
  Chain<3> chain{ChainParams::paper()};
  EulerChainModel<3> model{chain};
  Vec<6> x0 = (Vec<6>() << 78.41 * deg, 28.04 * deg, 28.09 * deg, 0, 0, 0).finished();
  Vec<6> target = (Vec<6>() << 60 * deg, 30 * deg, 36.8699 * deg, 0, 0, 0).finished();
  QuadraticCost<6, 3> cost = QuadraticCost<6, 3>::terminal_and_effort(target, 1e-4);
  double dt = 1e-3;
  int N = 500;
  double r = 1e-4;
};

// The test's own rollout and adjoint (independent of the solver's code): J(u) of docs/reference_problem.md and
// dJ/du_k = dt r u_k + dt F_u^T p_{k+1}, p_N = x_N - x*, p_k = p_{k+1} + dt F_x^T p_{k+1}.
double paper_cost(const PaperFreePhase& P, const std::vector<Vec<3>>& u, std::vector<Vec<6>>* xs = nullptr) {
  Vec<6> x = P.x0;
  double J = 0;
  if (xs) xs->assign(1, x);
  for (int k = 0; k < P.N; ++k) {
    J += 0.5 * P.dt * P.r * u[k].squaredNorm();
    x = x + P.dt * free_dynamics(P.chain, x, u[k]);
    if (xs) xs->push_back(x);
  }
  return J + 0.5 * (x - P.target).squaredNorm();
}
// Returns max_k |dJ/du_k|_inf and, in *scale, max_k max(|dt r u_k|, |dt F_u^T p|) (the two terms
// that cancel at a stationary point).
double paper_gradient(const PaperFreePhase& P, const std::vector<Vec<3>>& u, std::vector<Vec<3>>* grad, double* scale) {
  std::vector<Vec<6>> xs;
  paper_cost(P, u, &xs);
  Vec<6> p = xs[P.N] - P.target;
  double gmax = 0, s = 0;
  if (grad) grad->assign(P.N, Vec<3>::Zero());
  for (int k = P.N - 1; k >= 0; --k) {
    Mat<6, 6> Fx;
    Mat<6, 3> Fu;
    free_dynamics(P.chain, xs[k], u[k], &Fx, &Fu);
    const Vec<3> a = P.dt * P.r * u[k], b = P.dt * Fu.transpose() * p;
    s = std::max({s, a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>()});
    gmax = std::max(gmax, (a + b).lpNorm<Eigen::Infinity>());
    if (grad) (*grad)[k] = a + b;
    p = p + P.dt * Fx.transpose() * p;
  }
  if (scale) *scale = s;
  return gmax;
}

// Dense KKT solve of   min sum_k 1/2 dt [(x_k - xr)' Q (x_k - xr) + (u_k - ur)' R (u_k - ur)]
//                          + 1/2 (x_N - xt)' Qf (x_N - xt)
// subject to x_{k+1} = A x_k + B u_k + c, x_0 given. Unknowns w = (u_0..u_{N-1}, x_1..x_N).
template <int NX, int NU>
std::vector<VecX> kkt_controls(const MatX& A, const MatX& B, const VecX& c, const QuadraticCost<NX, NU>& cost,
                               const VecX& x0, double dt, int N) {
  const int nx = static_cast<int>(A.rows()), nu = static_cast<int>(B.cols());
  const int nw = N * (nu + nx), ne = N * nx;
  MatX H = MatX::Zero(nw, nw), G = MatX::Zero(ne, nw);
  VecX h = VecX::Zero(nw), b = VecX::Zero(ne);
  auto ui = [&](int k) { return k * nu; };
  auto xi = [&](int k) { return N * nu + (k - 1) * nx; };  // x_k for k = 1..N
  for (int k = 0; k < N; ++k) {
    H.block(ui(k), ui(k), nu, nu) = dt * MatX(cost.R);
    h.segment(ui(k), nu) = -dt * MatX(cost.R) * VecX(cost.u_ref);
  }
  for (int k = 1; k < N; ++k) {
    H.block(xi(k), xi(k), nx, nx) = dt * MatX(cost.Q);
    h.segment(xi(k), nx) = -dt * MatX(cost.Q) * VecX(cost.x_ref);
  }
  H.block(xi(N), xi(N), nx, nx) = MatX(cost.Qf);
  h.segment(xi(N), nx) = -MatX(cost.Qf) * VecX(cost.x_target);
  for (int k = 0; k < N; ++k) {
    const int row = k * nx;
    G.block(row, xi(k + 1), nx, nx) = MatX::Identity(nx, nx);
    G.block(row, ui(k), nx, nu) = -B;
    b.segment(row, nx) = c;
    if (k == 0)
      b.segment(row, nx) += A * x0;
    else
      G.block(row, xi(k), nx, nx) = -A;
  }
  MatX KKT = MatX::Zero(nw + ne, nw + ne);
  KKT.topLeftCorner(nw, nw) = H;
  KKT.topRightCorner(nw, ne) = G.transpose();
  KKT.bottomLeftCorner(ne, nw) = G;
  VecX rhs(nw + ne);
  rhs << -h, b;
  const VecX sol = KKT.fullPivLu().solve(rhs);
  std::vector<VecX> u(N);
  for (int k = 0; k < N; ++k) u[k] = sol.segment(ui(k), nu);
  return u;
}

// Catches InvalidArgument and checks the message names `field`.
template <class F>
void check_invalid(F&& f, const std::string& field) {
  bool thrown = false;
  try {
    f();
  } catch (const InvalidArgument& e) {
    thrown = true;
    INFO("message: " << e.what());
    CHECK(std::string(e.what()).find(field) != std::string::npos);
  }
  INFO("expected InvalidArgument naming " << field);
  CHECK(thrown);
}

// The solutions of the three modes from zero torque, computed once.
struct Solved {
  PaperFreePhase P;
  IlqrResult<6, 3> robust, paper, ddp;
  Solved() {
    for (IlqrMode m : {IlqrMode::Robust, IlqrMode::Paper, IlqrMode::Ddp}) {
      IlqrSettings s;
      s.mode = m;
      Ilqr<3> solver(P.model, P.cost, P.dt, P.N, s);
      (m == IlqrMode::Robust ? robust : m == IlqrMode::Paper ? paper : ddp) = solver.solve(P.x0);
    }
  }
};
const Solved& solved() {
  static const Solved s;
  return s;
}
}  // namespace

TEST_CASE("OneIterationOnLinearQuadraticProblemEqualsDenseKkt") {
  // A random linear system with general Q, R, Qf and references: the LQ subproblem is exact, so
  // one step of every mode (alpha = 1, mu = 0) must land on the optimum.
  constexpr int NX = 4, NU = 2;
  const int N = 25;
  const double dt = 0.05;
  Mat<NX, NX> A = Mat<NX, NX>::Identity() + 0.1 * Mat<NX, NX>(random_vector(NX * NX, -1, 1).reshaped(NX, NX));
  Mat<NX, NU> B = Mat<NX, NU>(random_vector(NX * NU, -1, 1).reshaped(NX, NU));
  Vec<NX> c = random_vector(NX, -0.1, 0.1);
  QuadraticCost<NX, NU> cost;
  const Mat<NX, NX> LQ = Mat<NX, NX>(random_vector(NX * NX, -1, 1).reshaped(NX, NX));
  cost.Q = LQ * LQ.transpose();
  const Mat<NU, NU> LR = Mat<NU, NU>(random_vector(NU * NU, -1, 1).reshaped(NU, NU));
  cost.R = LR * LR.transpose() + 0.5 * Mat<NU, NU>::Identity();
  cost.Qf = 3 * Mat<NX, NX>::Identity();
  cost.x_target = random_vector(NX, -1, 1);
  cost.x_ref = random_vector(NX, -1, 1);
  cost.u_ref = random_vector(NU, -1, 1);
  const Vec<NX> x0 = random_vector(NX, -1, 1);
  const std::vector<VecX> u_kkt = kkt_controls(MatX(A), MatX(B), VecX(c), cost, VecX(x0), dt, N);

  LinearModel<NX, NU> model(A, B, c);
  for (IlqrMode mode : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) {
    IlqrSettings s;
    s.mode = mode;
    s.max_iterations = 1;
    IlqrSolver<LinearModel<NX, NU>> solver(model, cost, dt, N, s);
    // From a non-zero warm start, so the u_k terms of eqs. 10 and 15 are exercised.
    std::vector<Vec<NU>> u0(N);
    for (auto& u : u0) u = random_vector(NU, -1, 1);
    const auto& r = solver.solve(x0, u0);
    INFO("mode " << to_string(mode));
    CHECK(r.iterations == 1);
    double worst = 0, scale = 0;
    for (int k = 0; k < N; ++k) {
      worst = std::max(worst, (VecX(r.u[k]) - u_kkt[k]).cwiseAbs().maxCoeff());
      scale = std::max(scale, u_kkt[k].cwiseAbs().maxCoeff());
    }
    // Both sides solve the same well-conditioned (cond ~1e3) linear system in double precision:
    // 1e-10 relative is the issue's bound and leaves ~1e3 ulps of margin.
    CHECK(worst <= 1e-10 * scale);
    // The optimum is a fixed point: the next backward pass finds nothing to do.
    CHECK(r.relative_gradient <= 1e-8);  // round-off of the adjoint pass on O(1) data, with margin
  }
}

TEST_CASE("TestAdjointGradientMatchesFiniteDifferences") {
  // The oracle used below is itself checked: its gradient against central differences of J.
  PaperFreePhase P;
  std::vector<Vec<3>> u(P.N), g;
  for (auto& uk : u) uk = random_vector(3, -0.01, 0.01);
  paper_gradient(P, u, &g, nullptr);
  for (int k : {0, 137, 499}) {
    for (int i = 0; i < 3; ++i) {
      const double h = 1e-6;  // u ~ 1e-2 N m: truncation h^2 J''' ~ 1e-12, round-off eps J / h ~ 1e-11
      std::vector<Vec<3>> up = u, um = u;
      up[k][i] += h;
      um[k][i] -= h;
      const double fd = (paper_cost(P, up) - paper_cost(P, um)) / (2 * h);
      INFO("k = " << k << ", i = " << i << ": adjoint " << g[k][i] << ", fd " << fd);
      // |dJ/du| ~ 1e-3..1: 1e-6 relative is well above the ~1e-9 FD error yet catches any wrong term.
      CHECK(std::abs(g[k][i] - fd) <= 1e-6 * std::max(std::abs(fd), 1e-3));
    }
  }
}

TEST_CASE("RobustDefaultReachesStationaryOptimumOfPaperFreePhase") {
  const Solved& S = solved();
  const auto& r = S.robust;
  INFO(r.brief_report());
  CHECK(r.status == IlqrStatus::Converged);
  double scale = 0;
  const double g = paper_gradient(S.P, r.u, nullptr, &scale);
  INFO("independent |dJ/du|_inf = " << g << ", scale " << scale);
  // At this optimum x_N - x* ~ 1e-8 rad, while the 500-step rollout carries ~1e-14 rad of
  // round-off in x_N: the costate, hence the gradient, is only known to ~1e-5 relative. 1e-3
  // relative is 100x that floor; from zero torque the relative gradient starts at 1.
  CHECK(g <= 1e-3 * scale);
  CHECK(paper_cost(S.P, r.u) == doctest::Approx(r.cost).epsilon(1e-12));  // same J by independent code (round-off)
  for (int i = 0; i < 3; ++i) {
    INFO("joint " << i << ": theta_N = " << r.x.back()[i] / deg << " deg");
    CHECK(std::abs(r.x.back()[i] - S.P.target[i]) / deg <= 1e-4);  // the issue's bound
    // "at rest": the optimum leaves ~1e-9 rad/s; 1e-4 deg/s is the same bound per second
    CHECK(std::abs(r.x.back()[3 + i]) / deg <= 1e-4);
  }
  // The paper's cost scale (docs/reference_problem.md: the optimum is about 1e-9).
  CHECK(r.cost > 1e-10);
  CHECK(r.cost < 1e-8);
  MESSAGE("robust: " << r.brief_report());
}

TEST_CASE("RobustAndDdpNeverIncreaseTheCost") {
  const Solved& S = solved();
  for (const auto* r : {&S.robust, &S.ddp}) {
    for (std::size_t i = 1; i < r->cost_history.size(); ++i) CHECK(r->cost_history[i] <= r->cost_history[i - 1]);
    for (const auto& it : r->trace) CHECK(it.cost_change >= 0);
  }
  // Also from random warm starts, other start states and a tight iteration budget.
  PaperFreePhase P;
  for (int trial = 0; trial < 4; ++trial) {
    IlqrSettings s;
    s.mode = trial % 2 ? IlqrMode::Ddp : IlqrMode::Robust;
    s.max_iterations = 8;
    Ilqr<3> solver(P.model, P.cost, P.dt, P.N, s);
    std::vector<Vec<3>> u(P.N);
    for (auto& uk : u) uk = random_vector(3, -0.05, 0.05);
    Vec<6> x0 = P.x0;
    x0.head<3>() += random_vector(3, -0.3, 0.3);
    const auto& r = solver.solve(x0, u);
    for (std::size_t i = 1; i < r.cost_history.size(); ++i) CHECK(r.cost_history[i] <= r.cost_history[i - 1]);
  }
}

TEST_CASE("AllModesReachTheSameLocalMinimumFromZeroTorque") {
  const Solved& S = solved();
  MESSAGE(S.robust.brief_report());
  MESSAGE(S.paper.brief_report());
  MESSAGE(S.ddp.brief_report());
  for (const auto* r : {&S.paper, &S.ddp}) {
    INFO(r->brief_report());
    CHECK(r->status == IlqrStatus::Converged);
    // Each mode stops with an expected reduction <= 1e-15 J; the rollouts agree to ~1e-13 J.
    // 1e-10 relative separates "same minimum" from any other (they differ by O(1) relative).
    CHECK(std::abs(r->cost - S.robust.cost) <= 1e-10 * S.robust.cost);
    double du = 0, us = 0;
    for (int k = 0; k < S.P.N; ++k) {
      du = std::max(du, (r->u[k] - S.robust.u[k]).cwiseAbs().maxCoeff());
      us = std::max(us, S.robust.u[k].cwiseAbs().maxCoeff());
    }
    INFO("max |u - u_robust| = " << du << " of " << us);
    // The gradient floor (1e-5 relative, see above) allows controls to differ by about the same.
    CHECK(du <= 1e-3 * us);
  }
  // The paper's literal step (open loop on the linearised system, no line search) raises the
  // cost in its first iterations before it converges; robust mode never does (checked above).
  bool paper_rose = false;
  for (const auto& it : S.paper.trace) paper_rose = paper_rose || it.cost_change < 0;
  MESSAGE("paper mode raised the cost in some iteration: " << std::string(paper_rose ? "yes" : "no"));
}

TEST_CASE("DiscreteModelJacobiansMatchCentralDifferences") {
  // A = df/dx and B = df/du of both Euler schemes against central differences of the step.
  PaperFreePhase P;
  const SemiImplicitEulerChainModel<3> semi(P.chain);
  for (int trial = 0; trial < 3; ++trial) {
    const Vec<6> x = random_vector(6, -2, 2);
    const Vec<3> u = random_vector(3, -0.05, 0.05);
    auto check = [&](const auto& model) {
      Mat<6, 6> A;
      Mat<6, 3> B;
      Vec<6> xn;
      model.step(x, u, P.dt, xn, &A, &B);
      const MatX A_fd = central_difference(
          [&](const Vec<6>& xx) {
            Vec<6> y;
            model.step(xx, u, P.dt, y);
            return y;
          },
          x, 6);
      const MatX B_fd = central_difference(
          [&](const Vec<3>& uu) {
            Vec<6> y;
            model.step(x, uu, P.dt, y);
            return y;
          },
          u, 6);
      INFO("rel err A " << rel_err(A, A_fd) << ", B " << rel_err(B, B_fd));
      CHECK(close_rel(A, A_fd, kCentralDiff));
      CHECK(close_rel(B, B_fd, kCentralDiff));
    };
    check(P.model);
    check(semi);
  }
}

TEST_CASE("DdpSecondDerivativesMatchSecondDifferences") {
  // Hxx = sum_i p_i d2f_i/dx2 and Hux against second central differences of p^T f.
  PaperFreePhase P;
  const Vec<6> x = (Vec<6>() << 1.1, 0.4, 0.6, 0.7, -1.2, 2.0).finished();
  const Vec<3> u = random_vector(3, -0.02, 0.02);
  const Vec<6> p = random_vector(6, -1, 1);
  Mat<6, 6> Hxx;
  Mat<3, 6> Hux;
  P.model.second_order(x, u, P.dt, p, Hxx, Hux);
  auto phi = [&](const Vec<6>& xx, const Vec<3>& uu) {
    Vec<6> xn;
    P.model.step(xx, uu, P.dt, xn);
    return p.dot(xn);
  };
  const double h = 1e-4;  // second differences: truncation h^2 ~ 1e-8, round-off eps |phi| / h^2 ~ 1e-8
  Mat<6, 6> Hfd;
  Mat<3, 6> Hux_fd;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      Vec<6> e_i = Vec<6>::Zero(), e_j = Vec<6>::Zero();
      e_i[i] = h;
      e_j[j] = h;
      Hfd(i, j) =
          (phi(x + e_i + e_j, u) - phi(x + e_i - e_j, u) - phi(x - e_i + e_j, u) + phi(x - e_i - e_j, u)) / (4 * h * h);
    }
    for (int a = 0; a < 3; ++a) {
      Vec<6> e_i = Vec<6>::Zero();
      Vec<3> e_a = Vec<3>::Zero();
      e_i[i] = h;
      e_a[a] = h;
      Hux_fd(a, i) =
          (phi(x + e_i, u + e_a) - phi(x + e_i, u - e_a) - phi(x - e_i, u + e_a) + phi(x - e_i, u - e_a)) / (4 * h * h);
    }
  }
  INFO("rel err Hxx " << rel_err(Hxx, Hfd) << ", Hux " << rel_err(Hux, Hux_fd));
  // Analytic against second differences of function values (~1e-8 relative, see h above); 1e-5
  // relative still catches a missing or mis-signed term (O(1) relative).
  CHECK(close_rel(Hxx, Hfd, 1e-5));
  CHECK(close_rel(Hux, Hux_fd, 1e-5));
  // Both discrete schemes against central differences of their own analytic Jacobians (A^T p, B^T p).
  const SemiImplicitEulerChainModel<3> semi(P.model.chain());
  auto check = [&](const auto& model) {
    Mat<6, 6> H, H_fd;
    Mat<3, 6> G, G_fd;
    model.second_order(x, u, P.dt, p, H, G);
    detail::second_order_by_differences(model, x, u, P.dt, p, H_fd, G_fd);
    INFO("rel err Hxx " << rel_err(H, H_fd) << ", Hux " << rel_err(G, G_fd));
    CHECK(close_rel(H, H_fd, kCentralDiff));
    CHECK(close_rel(G, G_fd, kCentralDiff));
  };
  check(P.model);
  check(semi);
}

TEST_CASE("WarmStartFromTheOptimumStopsAtOnceAndReusesTheWorkspace") {
  const Solved& S = solved();
  Ilqr<3> solver(S.P.model, S.P.cost, S.P.dt, S.P.N);
  const auto& r = solver.solve(S.P.x0, S.robust.u);
  CHECK(r.status == IlqrStatus::Converged);
  CHECK(r.iterations <= 2);  // already stationary: at most a couple of round-off-level steps
  const auto& r2 = solver.resolve(S.P.x0);
  CHECK(r2.status == IlqrStatus::Converged);
  CHECK(r2.x.size() == static_cast<std::size_t>(S.P.N + 1));
  CHECK(std::abs(r2.cost - S.robust.cost) <= 1e-10 * S.robust.cost);  // see AllModesReach...
}

TEST_CASE("FeedbackPolicyReproducesTheNominalAndRejectsAPerturbation") {
  const Solved& S = solved();
  const IlqrPolicy<3> policy(S.robust);
  CHECK(policy.horizon() == S.P.N);
  // On the nominal state the law returns the nominal control.
  for (int k : {0, 250, 499}) CHECK(close_rel(policy.feedback(S.robust.x[k], k), S.robust.u[k], kRoundOff));
  // k is clamped into range.
  CHECK(close_rel(policy.feedback(S.robust.x[0], -5), S.robust.u[0], kRoundOff));
  CHECK(close_rel(policy.feedback(S.robust.x[S.P.N - 1], 10000), S.robust.u[S.P.N - 1], kRoundOff));
  CHECK(policy.index_at(0.2505) == 250);
  // Closed loop from a perturbed start ends much nearer the target than the open-loop controls.
  Vec<6> xc = S.P.x0, xo = S.P.x0;
  xc[0] += 2 * deg;
  xo[0] += 2 * deg;
  for (int k = 0; k < S.P.N; ++k) {
    xc = xc + S.P.dt * free_dynamics(S.P.chain, xc, policy.feedback(xc, k));
    xo = xo + S.P.dt * free_dynamics(S.P.chain, xo, S.robust.u[k]);
  }
  const double ec = (xc - S.P.target).norm(), eo = (xo - S.P.target).norm();
  INFO("closed-loop final error " << ec << ", open-loop " << eo);
  CHECK(ec < 0.1 * eo);  // the LQ gains correct most of a 2 deg error; open loop keeps all of it
}

TEST_CASE("ControlBoundsAreRespectedAndTheBoxOptimumIsStationary") {
  PaperFreePhase P;
  // The unconstrained optimum peaks at ~0.0106 N m on MCP: 0.01 N m makes the bound active at the
  // start while staying mild (tighter bounds converge slowly, see IlqrSettings::full_box).
  const double umax = 0.01;
  Ilqr<3> solver(P.model, P.cost, P.dt, P.N);
  solver.set_control_bounds(Vec<3>::Constant(-umax), Vec<3>::Constant(umax));
  const auto& r = solver.solve(P.x0);
  INFO(r.brief_report());
  CHECK(r.status == IlqrStatus::Converged);
  std::vector<Vec<3>> g;
  double scale = 0;
  paper_gradient(P, r.u, &g, &scale);
  int active = 0;
  double worst = 0;
  for (int k = 0; k < P.N; ++k) {
    for (int i = 0; i < 3; ++i) {
      CHECK(std::abs(r.u[k][i]) <= umax);
      // Projected gradient (KKT of the box): zero when free, pointing outward when at a bound.
      const bool at_hi = r.u[k][i] >= umax, at_lo = r.u[k][i] <= -umax;
      active += at_hi || at_lo;
      const double pg = at_hi ? std::max(g[k][i], 0.0) : at_lo ? std::min(g[k][i], 0.0) : g[k][i];
      worst = std::max(worst, std::abs(pg));
    }
  }
  INFO("active bounds " << active << ", projected gradient " << worst << " of scale " << scale);
  CHECK(active > 0);             // the bound matters
  CHECK(worst <= 1e-3 * scale);  // same floor argument as the unconstrained optimum
  // The bounded optimum costs more than the free one.
  CHECK(r.cost > solved().robust.cost);
}

TEST_CASE("DynamicSizeSolverMatchesFixedSize") {
  const Solved& S = solved();
  const Chain<Dynamic> chain(ChainParams::paper());
  const EulerChainModel<Dynamic> model(chain);
  auto cost = QuadraticCost<Dynamic, Dynamic>::terminal_and_effort(VecX(S.P.target), 1e-4);
  Ilqr<Dynamic> solver(model, cost, S.P.dt, S.P.N);
  const auto& r = solver.solve(VecX(S.P.x0));
  CHECK(r.status == IlqrStatus::Converged);
  CHECK(std::abs(r.cost - S.robust.cost) <= 1e-10 * S.robust.cost);  // same algorithm, same optimum (see above)
}

namespace {
// EulerChainModel<3> with the backward passes' explicit-Euler block products switched off: the dense
// 6 x 6 products of A and B, as every other model takes them (ilqr_backward.hpp).
struct DenseEulerChainModel : EulerChainModel<3> {
  using EulerChainModel<3>::EulerChainModel;
  static constexpr bool kExplicitEulerBlocks = false;
};

MatX random_matrix(int rows, int cols, double lo, double hi) {
  MatX m(rows, cols);
  for (int j = 0; j < cols; ++j) m.col(j) = random_vector(rows, lo, hi);
  return m;
}

// Explicit Euler's block products against the dense ones, for a random A = [I, h I; P, Q], B = [0; Bv]
// and a random symmetric V (n joints).
template <int n>
void check_euler_blocks_against_dense() {
  constexpr int nx = 2 * n;
  const double h = 1e-3;
  Mat<nx, nx> A = Mat<nx, nx>::Identity();
  A.template topRightCorner<n, n>() = h * Mat<n, n>::Identity();
  A.template bottomRows<n>() = random_matrix(n, nx, -2, 2);
  Mat<nx, n> B = Mat<nx, n>::Zero();
  B.template bottomRows<n>() = random_matrix(n, n, -2, 2);
  const Mat<nx, nx> W = random_matrix(nx, nx, -1, 1);
  const Mat<nx, nx> V = W + W.transpose();  // the passes keep V_xx exactly symmetric (symmetric_part)
  const Vec<nx> x = VecX(random_vector(nx, -1, 1));

  const detail::EulerBlocks<nx, n> e(A, B);
  Vec<nx> Atx;
  Vec<n> Btx;
  e.At_times(x, Atx);
  e.Bt_times(x, Btx);
  Mat<nx, nx> SA, Qxx, scratch;
  Mat<nx, n> SB, Qxu;
  Mat<n, n> Quu;
  e.congruences(V, SA, SB, Qxx, Qxu, Quu, scratch);
  // Each entry is a sum of at most 2 nx products of entries <= 2 * 2 in size (|V| <= 2, |A| <= 2), summed
  // in another order than the dense product's (and Qxx as (V A)^T A rather than A^T (V A)): the two differ
  // by a few roundings of that sum, ~2 nx * 4 * 2^-52 * |sum|; 1e-13 of the largest entry is that with a
  // margin of ~10 for n = 6, and a wrong block (a transpose, a missing h or I) is O(1) off.
  auto near = [](const auto& a, const auto& b) {
    return (a - b).cwiseAbs().maxCoeff() <= 1e-13 * std::max(1.0, b.cwiseAbs().maxCoeff());
  };
  CHECK(near(Atx, (A.transpose() * x).eval()));
  CHECK(near(Btx, (B.transpose() * x).eval()));
  CHECK(near(SA, (V * A).eval()));
  CHECK(near(SB, (V * B).eval()));
  CHECK(near(Qxx, (A.transpose() * V * A).eval()));
  CHECK(near(Qxu, (A.transpose() * V * B).eval()));
  CHECK(near(Quu, (B.transpose() * V * B).eval()));
}
}  // namespace

TEST_CASE("ExplicitEulerBlockProductsEqualTheDenseProducts") {
  static_assert(Ilqr<3>::kEulerBlocks);
  static_assert(!IlqrSolver<DenseEulerChainModel>::kEulerBlocks);
  static_assert(!Ilqr<Dynamic>::kEulerBlocks);  // fixed sizes only
  for (int trial = 0; trial < 5; ++trial) {
    check_euler_blocks_against_dense<3>();
    check_euler_blocks_against_dense<6>();
  }
}

TEST_CASE("TheBlockBackwardPassFollowsTheDenseOne") {
  // The same solve with the block products (Ilqr<3>) and the dense ones: the same iterates up to round-off.
  const Solved& S = solved();
  const DenseEulerChainModel dense_model(S.P.chain);
  for (IlqrMode m : {IlqrMode::Robust, IlqrMode::Ddp}) {
    IlqrSettings s;
    s.mode = m;
    IlqrSolver<DenseEulerChainModel> dense(dense_model, S.P.cost, S.P.dt, S.P.N, s);
    const auto& rd = dense.solve(S.P.x0);
    const auto& rb = m == IlqrMode::Robust ? S.robust : S.ddp;
    INFO("blocks: " << rb.brief_report() << "; dense: " << rd.brief_report());
    CHECK(rd.status == IlqrStatus::Converged);
    CHECK(rd.iterations == rb.iterations);
    REQUIRE(rd.trace.size() == rb.trace.size());
    for (std::size_t i = 0; i < rd.trace.size(); ++i) CHECK(rd.trace[i].step == rb.trace[i].step);
    // Both stop at the optimum, whose cost the rollouts agree on to ~1e-13 J (AllModesReachTheSameLocalMinimum);
    // a pass that was wrong by more than round-off would not take the same steps to the same cost.
    CHECK(std::abs(rd.cost - rb.cost) <= 1e-12 * rb.cost);
    double du = 0, us = 0;
    for (int k = 0; k < S.P.N; ++k) {
      du = std::max(du, (rd.u[k] - rb.u[k]).cwiseAbs().maxCoeff());
      us = std::max(us, rb.u[k].cwiseAbs().maxCoeff());
    }
    MESSAGE(to_string(m) << ": max |u_dense - u_blocks| = " << du << " of " << us);
    // The gradient floor of the stop (1e-5 relative, RobustDefaultReaches...) bounds how far two runs that
    // differ only in round-off can end apart; measured ~1e-9 relative here.
    CHECK(du <= 1e-5 * us);
  }
}

TEST_CASE("IterationLimitIsAStatusNotAnException") {
  PaperFreePhase P;
  IlqrSettings s;
  s.max_iterations = 2;
  Ilqr<3> solver(P.model, P.cost, P.dt, P.N, s);
  const auto& r = solver.solve(P.x0);
  CHECK(r.status == IlqrStatus::IterationLimit);
  CHECK(r.iterations == 2);
  CHECK(r.cost_history.size() == 3);
  CHECK(std::isfinite(r.cost));
  CHECK(r.brief_report().find("iteration limit") != std::string::npos);
}

TEST_CASE("NonFiniteRolloutIsAStatus") {
  // An absurd warm start (1e200 N m) overflows the rollout: reported, never thrown or NaN-silent.
  PaperFreePhase P;
  Ilqr<3> solver(P.model, P.cost, P.dt, P.N);
  std::vector<Vec<3>> u(P.N, Vec<3>::Constant(1e200));
  const auto& r = solver.solve(P.x0, u);
  CHECK(r.status == IlqrStatus::NonFinite);
}

TEST_CASE("BadInputIsInvalidArgumentNamingTheField") {
  PaperFreePhase P;
  auto bad = P.cost;
  bad.R(1, 1) = -1e-4;
  check_invalid([&] { Ilqr<3>(P.model, bad, P.dt, P.N); }, "cost.R");
  bad = P.cost;
  bad.R.setZero();
  check_invalid([&] { Ilqr<3>(P.model, bad, P.dt, P.N); }, "positive definite");
  bad = P.cost;
  bad.Qf(0, 1) = 1;  // not symmetric
  check_invalid([&] { Ilqr<3>(P.model, bad, P.dt, P.N); }, "cost.Qf");
  check_invalid([&] { Ilqr<3>(P.model, P.cost, P.dt, 0); }, "horizon");
  check_invalid([&] { Ilqr<3>(P.model, P.cost, 0.0, P.N); }, "dt");
  check_invalid([&] { Ilqr<3>(P.model, P.cost, -1e-3, P.N); }, "dt");
  IlqrSettings s;
  s.line_search_factor = 1.5;
  check_invalid([&] { Ilqr<3>(P.model, P.cost, P.dt, P.N, s); }, "line_search_factor");
  Ilqr<3> solver(P.model, P.cost, P.dt, P.N);
  Vec<6> x0 = P.x0;
  x0[2] = std::nan("");
  check_invalid([&] { solver.solve(x0); }, "x0");
  check_invalid([&] { solver.solve(P.x0, std::vector<Vec<3>>(P.N - 1, Vec<3>::Zero())); }, "u_init");
  check_invalid([&] { solver.set_control_bounds(Vec<3>::Constant(1), Vec<3>::Constant(-1)); }, "lower");
  IlqrSettings paper;
  paper.mode = IlqrMode::Paper;
  Ilqr<3> bounded(P.model, P.cost, P.dt, P.N, paper);
  bounded.set_control_bounds(Vec<3>::Constant(-1), Vec<3>::Constant(1));
  check_invalid([&] { bounded.solve(P.x0); }, "mode");
  // Wrong sizes at run time.
  const Chain<Dynamic> chain(ChainParams::paper());
  const EulerChainModel<Dynamic> model(chain);
  auto cost = QuadraticCost<Dynamic, Dynamic>::terminal_and_effort(VecX::Zero(6), 1e-4);
  Ilqr<Dynamic> dyn(model, cost, P.dt, 10);
  check_invalid([&] { dyn.solve(VecX::Zero(4)); }, "x0");
  check_invalid([&] { dyn.solve(VecX::Zero(6), std::vector<VecX>(10, VecX::Zero(2))); }, "u_init[0]");
  auto wrong = QuadraticCost<Dynamic, Dynamic>::terminal_and_effort(VecX::Zero(8), 1e-4);
  check_invalid([&] { Ilqr<Dynamic>(model, wrong, P.dt, 10); }, "cost.Q");
}

// Regression (found by the UBSan build in CI): the solver's LLT workspaces were made by Eigen's
// LLT(Index), which leaves the status uninitialised, then moved into place, which reads it. Under
// UBSan constructing the solver below failed; the workspace is now a factorised identity.
TEST_CASE("LltWorkspaceIsInitialisedBeforeUse") {
  const auto llt = initialised_llt<Mat<2, 2>>(2);
  CHECK(llt.info() == Eigen::Success);
  CHECK(llt.matrixL().toDenseMatrix() == Mat<2, 2>::Identity());  // exact: the factor of I is I
  const auto dyn = initialised_llt<MatX>(3);
  CHECK(dyn.info() == Eigen::Success);
  CHECK(dyn.matrixLLT().rows() == 3);
  BoxQp<2> qp;
  qp.resize(2);  // moves an LLT into place: under UBSan, the path that failed
  CHECK(qp.llt.info() == Eigen::Success);
}
