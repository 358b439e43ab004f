// Robust mode's end game (IlqrSettings::end_game): once Gauss-Newton stalls at full steps, the
// exact second-order terms (ddp mode's) take over. Checked on the paper's free phase and a second
// start posture against the ddp mode's optimum and against Gauss-Newton alone (end game off).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
const double deg = M_PI / 180.0;

// The reference free phase of docs/reference_problem.md, from a start posture given in degrees.
struct FreePhase {
  Chain<3> chain{ChainParams::paper()};
  EulerChainModel<3> model{chain};
  Vec<6> target = (Vec<6>() << 60 * deg, 30 * deg, 36.8699 * deg, 0, 0, 0).finished();
  QuadraticCost<6, 3> cost = QuadraticCost<6, 3>::terminal_and_effort(target, 1e-4);
  double dt = 1e-3;
  int N = 500;
  Vec<6> x0;
  FreePhase(double a, double b, double c) { x0 << a * deg, b * deg, c * deg, 0, 0, 0; }
};

IlqrResult<6, 3> solve(const FreePhase& P, IlqrMode mode, bool end_game) {
  IlqrSettings s;
  s.mode = mode;
  s.end_game = end_game;
  Ilqr<3> solver(P.model, P.cost, P.dt, P.N, s);
  return solver.solve(P.x0);
}

// The paper's start (eq. 53's free phase) and a second posture of the same finger, also at rest on
// the free side (fingertip ~4 cm from the surface), reaching the same contact posture.
const FreePhase kStarts[] = {{78.41, 28.04, 28.09}, {70, 45, 20}};
}  // namespace

TEST_CASE("EndGameReachesTheDdpOptimumInNoMoreIterationsThanGaussNewton") {
  for (const FreePhase& P : kStarts) {
    const auto robust = solve(P, IlqrMode::Robust, true);
    const auto gauss_newton = solve(P, IlqrMode::Robust, false);
    const auto ddp = solve(P, IlqrMode::Ddp, false);
    INFO("start " << P.x0.head<3>().transpose() / deg);
    INFO("robust: " << robust.brief_report());
    INFO("gauss-newton: " << gauss_newton.brief_report());
    INFO("ddp: " << ddp.brief_report());
    REQUIRE(robust.converged());
    REQUIRE(gauss_newton.converged());
    REQUIRE(ddp.converged());
    // Each solve stops with an expected reduction <= 1e-15 J and the rollouts agree to ~1e-13 J:
    // 1e-10 relative leaves 1000x room for that (the bound test_ilqr's AllModesReachTheSameLocalMinimum
    // uses), and is 10x tighter than the 1e-9 "at the optimum" mark of bench_ilqr --optimum.
    CHECK(std::abs(robust.cost - ddp.cost) <= 1e-10 * ddp.cost);
    CHECK(std::abs(robust.cost - gauss_newton.cost) <= 1e-10 * ddp.cost);
    CHECK(robust.iterations <= gauss_newton.iterations);
    // The end game ran: some iterations used the second-order pass, and the first of them followed
    // a full Gauss-Newton step at mu = 0 (the switch's condition).
    int first = -1;
    for (const auto& it : robust.trace)
      if (it.second_order) {
        first = it.iteration;
        break;
      }
    REQUIRE(first >= 1);
    CHECK(robust.trace[first - 1].step == 1);  // exact: the line search's first trial is alpha = 1
    CHECK(robust.trace[first - 1].regularization == 0);
    CHECK_FALSE(robust.trace[first - 1].second_order);
    // Robust mode never increases the cost, in the end game too.
    for (std::size_t i = 1; i < robust.cost_history.size(); ++i)
      CHECK(robust.cost_history[i] <= robust.cost_history[i - 1]);
    MESSAGE("end game " << robust.iterations << " iterations (second order from " << first << "), Gauss-Newton "
                        << gauss_newton.iterations << ", ddp " << ddp.iterations);
  }
}

TEST_CASE("EndGameOffIsGaussNewtonThroughout") {
  const auto r = solve(kStarts[0], IlqrMode::Robust, false);
  REQUIRE(r.converged());
  for (const auto& it : r.trace) CHECK_FALSE(it.second_order);
}

TEST_CASE("EndGameContractionOutOfRangeNamesTheField") {
  const FreePhase& P = kStarts[0];
  for (double c : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    IlqrSettings s;
    s.end_game_contraction = c;
    bool thrown = false;
    try {
      Ilqr<3> solver(P.model, P.cost, P.dt, P.N, s);
    } catch (const InvalidArgument& e) {
      thrown = true;
      CHECK(std::string(e.what()).find("end_game_contraction") != std::string::npos);
    }
    CHECK(thrown);
  }
}
