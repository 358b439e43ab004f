// The free-phase iLQR on the lagged finger (issue 18, item 2): the paper's free phase with a T = 40 ms torque lag
// solved in every mode, the solver's cost against an independent rollout, the surface clearance through
// LaggedStatePenalty, and a warm re-solve without heap allocation (the pattern of test_no_malloc_ilqr.cpp).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/lagged_model.hpp"
#include "finger_lq/control/lagged_penalty.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "support/allocation_counter.hpp"
#include "support/paper_fixtures.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {

using LaggedIlqr = IlqrSolver<LaggedChainModel<3>>;

//! The paper's free phase (eq. 53: Qf = I on (theta, thetadot), R = 1e-4 I, 500 steps of 1 ms) through a lag:
//! the finger starts at rest with zero torque (no gravity in the paper's plane), and the torque state carries no
//! terminal weight.
struct LaggedFreePhase {
  double dt = 1e-3;
  int N = 500;
  LaggedChainModel<3> model{paper_chain(), ActuatorParams::lag(0.04)};
  Vec<9> z0 = Vec<9>::Zero(), target = Vec<9>::Zero();
  QuadraticCost<9, 3> cost;
  LaggedFreePhase() {
    z0.head<3>() = paper_start();
    target.head<3>() = paper_theta0();
    cost = QuadraticCost<9, 3>::terminal_and_effort(target, 1e-4);
    cost.Qf.bottomRightCorner<3, 3>().setZero();
  }
};

//! J of eq. 9 for the lagged model by an independent rollout (no solver code).
double rollout_cost(const LaggedFreePhase& P, const std::vector<Vec<3>>& u, Vec<9>* zN = nullptr) {
  Vec<9> z = P.z0, zn;
  double J = 0;
  for (int k = 0; k < P.N; ++k) {
    J += 0.5 * P.dt * u[k].dot(P.cost.R * u[k]);
    P.model.step(z, u[k], P.dt, zn);
    z = zn;
  }
  const Vec<9> e = z - P.target;
  if (zN) *zN = z;
  return J + 0.5 * e.dot(P.cost.Qf * e);
}

}  // namespace

TEST_CASE("LaggedFreePhaseConvergesInEveryModeToTheSameMinimum") {
  const LaggedFreePhase P;
  std::vector<IlqrResult<9, 3>> results;
  for (IlqrMode m : {IlqrMode::Robust, IlqrMode::Paper, IlqrMode::Ddp}) {
    IlqrSettings s;
    s.mode = m;
    LaggedIlqr solver(P.model, P.cost, P.dt, P.N, s);
    const auto& r = solver.solve(P.z0);
    MESSAGE("T = 40 ms, " << std::string(to_string(m)) << ": " << r.brief_report());
    CHECK(r.status == IlqrStatus::Converged);
    results.push_back(r);
  }
  const auto& robust = results.front();
  // The solver's cost is the cost of its controls, by independent code: round-off of a 500-step sum.
  Vec<9> zN;
  CHECK(rollout_cost(P, robust.u, &zN) == doctest::Approx(robust.cost).epsilon(1e-12));
  for (int i = 0; i < 3; ++i) {
    INFO("joint " << i << ": theta_N = " << zN[i] / kDeg << " deg");
    CHECK(std::abs(zN[i] - P.target[i]) / kDeg <= 1e-4);  // the free phase's bound (test_ilqr.cpp)
    CHECK(std::abs(zN[3 + i]) / kDeg <= 1e-4);            // at rest, per second
  }
  // Stationary for the lagged problem itself, by central differences of the independent rollout: at the optimum
  // dJ/du_k is ~1e-3 of its size at zero torque (the free phase's gradient floor, test_ilqr.cpp's
  // RobustDefaultReachesStationaryOptimumOfPaperFreePhase) where a non-optimum has O(1) of it.
  auto fd_gradient = [&](const std::vector<Vec<3>>& u, int k, int i) {
    const double h = 1e-6;  // u ~ 1e-2 N m: truncation h^2 J''' ~ 1e-12, round-off eps J / h ~ 1e-10 of J
    std::vector<Vec<3>> up = u, um = u;
    up[k][i] += h;
    um[k][i] -= h;
    return (rollout_cost(P, up) - rollout_cost(P, um)) / (2 * h);
  };
  const std::vector<Vec<3>> zero(P.N, Vec<3>::Zero());
  double g0 = 0, g_opt = 0;
  for (int k : {0, 250, 499})
    for (int i = 0; i < 3; ++i) {
      g0 = std::max(g0, std::abs(fd_gradient(zero, k, i)));
      g_opt = std::max(g_opt, std::abs(fd_gradient(robust.u, k, i)));
    }
  INFO("|dJ/du| at zero torque " << g0 << ", at the optimum " << g_opt);
  CHECK(g0 > 0);
  CHECK(g_opt <= 1e-3 * g0);
  for (std::size_t i = 1; i < robust.cost_history.size(); ++i)
    CHECK(robust.cost_history[i] <= robust.cost_history[i - 1]);  // robust mode never raises the cost
  for (std::size_t m = 1; m < results.size(); ++m) {
    // As AllModesReachTheSameLocalMinimumFromZeroTorque: each mode stops at an expected reduction far below
    // 1e-10 of J, and a different minimum would differ by O(1) relative.
    INFO(results[m].brief_report());
    CHECK(std::abs(results[m].cost - robust.cost) <= 1e-10 * robust.cost);
  }
}

TEST_CASE("LaggedStatePenaltyIsTheChainPenaltyOnTheChainBlock") {
  const SurfaceClearance<3, 1> inner(paper_chain(), paper_surface(), {1e4, 1e-3, 0.05}, 1e-3, 100);
  const LaggedStatePenalty<3> lagged(inner, 3);
  Vec<9> z;
  z << paper_theta0(), 0.1, -0.2, 0.3, 0.01, 0.02, -0.01;  // on the surface: the margin makes the penalty active
  const Vec<6> x = z.head<6>();
  for (int k : {0, 99}) {
    CHECK(lagged.value(z, k) == inner.value(x, k));
    Vec<9> g = Vec<9>::Constant(1);
    Mat<9, 9> H = Mat<9, 9>::Identity();
    Vec<6> gx = Vec<6>::Constant(1);
    Mat<6, 6> Hx = Mat<6, 6>::Identity();
    lagged.accumulate(z, k, 2.0, g, H);
    inner.accumulate(x, k, 2.0, gx, Hx);
    CHECK(close_rel(g.head<6>(), gx, kRoundOff));  // (1 + g) vs 1 + g: one rounding apart
    CHECK(close_rel(H.topLeftCorner<6, 6>(), Hx, kRoundOff));
    CHECK(g.tail<3>() == Vec<3>::Constant(1));  // the torque block is untouched
    CHECK(H.bottomRightCorner<3, 3>() == Mat<3, 3>::Identity());
    CHECK(H.topRightCorner<6, 3>().cwiseAbs().maxCoeff() == 0.0);
  }
  CHECK(inner.value(x, 0) > 0);  // the comparison above is not vacuous
}

TEST_CASE("LaggedWarmResolveMakesNoHeapAllocation") {
  // The iterations of every mode on the lagged model (fixed n = 3, with the clearance penalty and control
  // bounds in robust mode) allocate nothing after the first solve, as test_no_malloc_ilqr.cpp for the chain.
  LaggedFreePhase P;
  const SurfaceClearance<3, 1> inner(paper_chain(), paper_surface(), {1e4, 1e-3, 0.05}, 1e-3, 100);
  const LaggedStatePenalty<3> penalty(inner, 3);
  for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) {
    for (bool extras : {false, true}) {
      if (extras && m != IlqrMode::Robust) continue;
      IlqrSettings s;
      s.mode = m;
      s.max_iterations = 5;  // the guard covers whole iterations; convergence is not the point here
      LaggedIlqr solver(P.model, P.cost, P.dt, 100, s);
      if (extras) {
        solver.set_control_bounds(Vec<3>::Constant(-0.005), Vec<3>::Constant(0.005));
        solver.set_running_penalty(&penalty);
      }
      solver.solve(P.z0);  // first solve: sizes settle
      const std::vector<Vec<3>> u_warm = solver.result().u;
      const long before = allocation_count();
      const auto& r1 = solver.solve(P.z0);
      const auto& r2 = solver.solve(P.z0, u_warm);
      const auto& r3 = solver.resolve(P.z0);
      const long news = allocation_count() - before;
      INFO("mode " << std::string(to_string(m)) << ", bounds and clearance " << extras);
      CHECK(news == 0);
      CHECK(r1.trace.size() >= 1);
      CHECK(std::isfinite(r2.cost + r3.cost));
    }
  }
}
