// Longer chains (issue 16, item 5): the uniform 6-link chain's curl of bench_ilqr.cpp (N = 500, r = 1e-4)
// converges in robust mode within 100 iterations, to a minimum checked by the test's own rollouts; on the
// 12-link chain the Gauss-Newton pass no longer fails to factor from round-off (the Joseph-form value update);
// and the well-posed 12-link curl (bench_ilqr's running velocity weight w = 1e-8) converges within 300
// iterations to a verified minimum that the continuous chain can follow.
// Run-time sized (Ilqr<Dynamic>, the library's compiled instantiation): no n = 6 or 12 engine to compile here.
// Run time in the Release build: ~0.6 s (the two 6-link solves), ~0.1 s (one 12-link iteration) and ~1 s
// (the well-posed 12-link solves and their checks).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
const double deg = M_PI / 180.0;

// bench_ilqr.cpp's Problem<n> for n != 3: ChainParams::uniform(n), first joint 78.41 -> 60 deg, the others
// 28 * 3 / n -> 33 * 3 / n deg, at rest; r = 1e-4, dt = 1 ms, N = 500; w: the running velocity weight
// (1/2 dt w |thetadot_k|^2 per step; bench_ilqr's kWellPosedVelocityWeight = 1e-8, 0: terminal and effort only).
struct UniformCurl {
  int n;
  Chain<Dynamic> chain;
  EulerChainModel<Dynamic> model;
  VecX x0, target;
  double dt = 1e-3, r = 1e-4, w = 0;
  int N = 500;
  explicit UniformCurl(int n_, double w_ = 0) : n(n_), chain(ChainParams::uniform(n_)), model(chain), w(w_) {
    x0 = VecX::Zero(2 * n);
    target = VecX::Zero(2 * n);
    for (int i = 0; i < n; ++i) {
      x0[i] = (i == 0 ? 78.41 : 28.0 * 3 / n) * deg;
      target[i] = (i == 0 ? 60.0 : 33.0 * 3 / n) * deg;
    }
  }
  QuadraticCost<Dynamic, Dynamic> cost() const {
    auto c = QuadraticCost<Dynamic, Dynamic>::terminal_and_effort(target, r);
    c.Q.bottomRightCorner(n, n).diagonal().setConstant(w);
    return c;
  }
  // The test's own rollout of J (docs/reference_problem.md's cost, plus the velocity term): explicit Euler of
  // free_dynamics.
  double J(const std::vector<VecX>& u) const {
    VecX x = x0;
    double c = 0;
    for (int k = 0; k < N; ++k) {
      c += 0.5 * dt * (r * u[k].squaredNorm() + w * x.tail(n).squaredNorm());
      x = x + dt * free_dynamics(chain, x, u[k]);
    }
    return c + 0.5 * (x - target).squaredNorm();
  }
};

// First-order optimality, from the test's own rollouts: along a direction d, J(u + h d) =
// J + g h + c h^2 / 2 + O(h^3); the decrease a step along d can still make is g^2 / (2 c). Within 1e-9 of
// the optimum (issue 16's mark) it must be <= 1e-9 J for every d, with c > 0 (a minimum along d). Central
// differences give g and c; h is grown until the second difference is 1e-4 J (so that J's round-off,
// ~1e-14 J over 500 steps, is 1e-10 of it), which keeps h d small enough for the O(h^3) term (~1e-4 of
// c h^2 relative, for a curvature that varies on the scale of u itself). The directions: each joint's torque
// over the whole horizon (smooth, the directions the proximal and the distal joints move in), and a
// late-horizon one on the distal joint (where B = dt M^-1 is largest: the stiffest direction).
// Returns the largest g^2 / (2 c J) over the directions.
double check_directional_minimum(const UniformCurl& P, const std::vector<VecX>& u, double cost) {
  const double J0 = P.J(u);
  CHECK(std::abs(J0 - cost) <= 1e-12 * cost);  // the test's rollout is the solver's J
  std::vector<std::vector<VecX>> dirs;
  for (int j = 0; j < P.n; ++j) {
    std::vector<VecX> d(P.N, VecX::Zero(P.n));
    for (int k = 0; k < P.N; ++k) d[k][j] = std::sin(M_PI * (k + 0.5) / P.N * (1 + j % 3));
    dirs.push_back(d);
  }
  {
    std::vector<VecX> d(P.N, VecX::Zero(P.n));
    for (int k = P.N - 20; k < P.N; ++k) d[k][P.n - 1] = 1;
    dirs.push_back(d);
  }
  double worst = 0;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    auto at = [&](double h) {
      std::vector<VecX> v = u;
      for (int k = 0; k < P.N; ++k) v[k] += h * dirs[i][k];
      return P.J(v);
    };
    double h = 1e-12, Jp = 0, Jm = 0;
    for (; h < 1; h *= 4) {
      Jp = at(h);
      Jm = at(-h);
      if (Jp + Jm - 2 * J0 >= 1e-4 * J0) break;
    }
    const double g = (Jp - Jm) / (2 * h), c = (Jp + Jm - 2 * J0) / (h * h);
    INFO("direction " << i << ": h " << h << ", g " << g << ", c " << c);
    REQUIRE(c > 0);
    CHECK(g * g / (2 * c) <= 1e-9 * J0);
    worst = std::max(worst, g * g / (2 * c) / J0);
  }
  return worst;
}

IlqrResult<Dynamic, Dynamic> solve(const UniformCurl& P, IlqrMode mode) {
  IlqrSettings s;
  s.mode = mode;
  Ilqr<Dynamic> solver(P.model, P.cost(), P.dt, P.N, s);
  return solver.solve(P.x0);
}

//! Robust and full DDP on the curl, both converged; robust never increases the cost and ends at DDP's minimum:
//! both stop with an expected reduction <= 1e-15 J (cost_tolerance) and the rollouts agree to ~1e-13 J, so 1e-10
//! leaves 1000x room (test_ilqr's bound for the paper's finger).
std::pair<IlqrResult<Dynamic, Dynamic>, IlqrResult<Dynamic, Dynamic>> solve_robust_and_ddp(const UniformCurl& P) {
  auto robust = solve(P, IlqrMode::Robust);
  auto ddp = solve(P, IlqrMode::Ddp);
  INFO("robust: " << robust.brief_report());
  INFO("ddp: " << ddp.brief_report());
  REQUIRE(robust.converged());
  REQUIRE(ddp.converged());
  for (std::size_t i = 1; i < robust.cost_history.size(); ++i)
    CHECK(robust.cost_history[i] <= robust.cost_history[i - 1]);  // robust mode never increases the cost
  CHECK(std::abs(robust.cost - ddp.cost) <= 1e-10 * ddp.cost);
  return {std::move(robust), std::move(ddp)};
}
}  // namespace

TEST_CASE("SixLinkCurlConvergesWithin100IterationsToAVerifiedMinimum") {
  const UniformCurl P(6);
  const auto [robust, ddp] = solve_robust_and_ddp(P);
  // Issue 16's target. Measured 60 here (run-time sized; the fixed-size engine of bench_ilqr: 53, 145 before
  // the end game's stall trigger, every step from the tenth backtracking): the count moves with round-off on
  // this chain, and 100 leaves it 40 iterations of room.
  CHECK(robust.iterations <= 100);

  const double worst = check_directional_minimum(P, robust.u, robust.cost);
  MESSAGE("6-link curl: robust " << robust.iterations << " iterations, ddp " << ddp.iterations << ", J "
                                 << robust.cost << ", largest decrease left along a direction " << worst << " J");
}

TEST_CASE("TwelveLinkGaussNewtonPassFactorsWithoutDamping") {
  // Before the Joseph-form value update, the first backward pass on this chain failed to factor a Q_uu
  // (round-off in V_xx; ilqr_backward.hpp) until mu = 1.85e7, and the damped step at alpha = 0.5 left
  // J = 2.0e-2 of the initial 5.4e-2. Now the first iteration takes the full Gauss-Newton step at mu = 0
  // and lands at 3.5e-5 (measured): 1e-3 J0 is a bound 15x above it and 20x below the damped step's.
  const UniformCurl P(12);
  IlqrSettings s;
  s.max_iterations = 1;
  Ilqr<Dynamic> solver(P.model, P.cost(), P.dt, P.N, s);
  const auto& r = solver.solve(P.x0);
  REQUIRE(r.trace.size() >= 1);
  CHECK(r.trace[0].regularization == 0);  // exact: mu starts at reg_init = 0 and was never raised
  CHECK(r.trace[0].step == 1);            // exact: the line search's first trial
  CHECK(r.cost_history[1] <= 1e-3 * r.cost_history[0]);
}

TEST_CASE("WellPosedTwelveLinkCurlConvergesWithin300IterationsToAVerifiedMinimum") {
  // Without a running state cost the 12-link curl is not well posed: its optimum whirls the light distal links
  // (11 g on 1.4 cm) at 70-250 rad/s on any grid, a motion so unstable open loop (|Phi(N, 0)| ~1e8) that
  // robust mode ends at the iteration limit and the controls it finds, applied to the continuous chain, end
  // ~220 away from the target in x (BENCHMARKS.md, "Longer chains, continued"). With the running velocity
  // weight w = 1e-8 (a speed of 1 rad/s costs what 10 mN m of torque costs) the optimum is a smooth curl.
  const UniformCurl P(12, 1e-8);
  const auto [robust, ddp] = solve_robust_and_ddp(P);
  // Issue 16's target is 300. Measured 5 (bench_ilqr's fixed-size engine: 5 as well); 20 is a regression bound
  // with room for the few iterations round-off can move the count by (the n = 6 row's count moved by 7).
  CHECK(robust.iterations <= 300);
  CHECK(robust.iterations <= 20);
  const double worst = check_directional_minimum(P, robust.u, robust.cost);

  // Well posed: moderate speeds, and a motion the continuous chain follows. The curl moves joint 1 by 18 deg
  // in 0.5 s (0.64 rad/s on average); measured max |thetadot| 0.72 rad/s, against 70-250 rad/s for the
  // terminal-only problem's iterates: 2 rad/s separates the two by 35x either side.
  double vmax = 0;
  for (const auto& x : robust.x) vmax = std::max(vmax, x.tail(P.n).cwiseAbs().maxCoeff());
  CHECK(vmax <= 2);
  // The same controls (held over each step) integrated by RK4 with 10 substeps per step: the continuous
  // chain's motion. It ends 8.4e-3 from x* (measured: explicit Euler's first-order global error over the
  // horizon, while the discrete end state is within 3e-8 of x*); the terminal-only problem's controls end
  // ~220 away. 0.05 is 6x the measured distance and 4400x below the ill-posed one's.
  VecX x = P.x0;
  const double h = P.dt / 10;
  for (int k = 0; k < P.N; ++k)
    for (int j = 0; j < 10; ++j) {
      const VecX k1 = free_dynamics(P.chain, x, robust.u[k]);
      const VecX k2 = free_dynamics(P.chain, VecX(x + h / 2 * k1), robust.u[k]);
      const VecX k3 = free_dynamics(P.chain, VecX(x + h / 2 * k2), robust.u[k]);
      const VecX k4 = free_dynamics(P.chain, VecX(x + h * k3), robust.u[k]);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  const double continuous_miss = (x - P.target).norm();
  CHECK(continuous_miss <= 0.05);
  MESSAGE("well-posed 12-link curl: robust " << robust.iterations << " iterations, ddp " << ddp.iterations << ", J "
                                             << robust.cost << ", largest decrease left along a direction " << worst
                                             << " J, max |thetadot| " << vmax << " rad/s, continuous chain ends "
                                             << continuous_miss << " from x*");
}

TEST_CASE("EndGameStallOutOfRangeNamesTheField") {
  const UniformCurl P(6);
  for (double v : {-1e-3, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    IlqrSettings s;
    s.end_game_stall = v;
    bool thrown = false;
    try {
      Ilqr<Dynamic> solver(P.model, P.cost(), P.dt, P.N, s);
    } catch (const InvalidArgument& e) {
      thrown = true;
      CHECK(std::string(e.what()).find("end_game_stall") != std::string::npos);
    }
    CHECK(thrown);
  }
}
