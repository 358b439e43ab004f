// The free phase's real-time paths make no heap allocation for compile-time sizes: a warm iLQR
// re-solve in every mode (n = 3, 6; n = 12 in test_no_malloc_long_chain.cpp) and the feedback
// policy, counted by the replaced malloc (support/allocation_counter.hpp) in the library's compiled
// code (n = 3) and in the size this file instantiates (n = 6).
#include <cmath>

#include "finger_lq/control/clearance_lagrangian.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "support/allocation_counter.hpp"
#include "support/paper_fixtures.hpp"
#include "support/resolve_check.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using finger_lq::test::check_resolve_allocates_nothing;
using finger_lq::test::kDeg;

TEST_CASE("WarmResolveOfTheSameSizeMakesNoHeapAllocation") {
  for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) {
    check_resolve_allocates_nothing<3>(m, false);
    check_resolve_allocates_nothing<6>(m, false);
  }
  check_resolve_allocates_nothing<3>(IlqrMode::Robust, true);
  for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp})
    check_resolve_allocates_nothing<3>(m, false, true);
}

TEST_CASE("FeedbackPolicyMakesNoHeapAllocation") {
  const Chain<3> chain(ChainParams::paper());
  const EulerChainModel<3> model(chain);
  const Vec<6> x0 = (Vec<6>() << 78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg, 0, 0, 0).finished();
  const Vec<6> target = (Vec<6>() << 60 * kDeg, 30 * kDeg, 36.8699 * kDeg, 0, 0, 0).finished();
  Ilqr<3> solver(model, QuadraticCost<6, 3>::terminal_and_effort(target, 1e-4), 1e-3, 50);
  IlqrPolicy<3> policy(solver.solve(x0));
  policy.set_control_bounds(Vec<3>::Constant(-1), Vec<3>::Constant(1));
  Vec<6> x = x0;
  Vec<3> u;
  const long before = test::allocation_count();
  double acc = 0;
  for (int k = 0; k < 60; ++k) {
    policy.feedback(x, k, u);
    acc += policy.feedback(x, k).sum() + policy.feedback_at_time(x, k * 1e-3).sum();
    x = x + 1e-3 * free_dynamics(chain, x, u);
  }
  CHECK(test::allocation_count() - before == 0);
  CHECK(std::isfinite(acc));
}

// The clearance's augmented Lagrangian (clearance_lagrangian.hpp): its multipliers are sized once, so a second
// outer loop - every inner solve, every multiplier and penalty update - allocates nothing (n = 3, the library's).
TEST_CASE("ClearanceOuterLoopMakesNoHeapAllocation") {
  const Chain<3> chain(ChainParams::paper());
  const EulerChainModel<3> model(chain);
  const Vec<6> x0 = (Vec<6>() << 78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg, 0, 0, 0).finished();
  const Vec<6> target = (Vec<6>() << 60 * kDeg, 30 * kDeg, 36.8699 * kDeg, 0, 0, 0).finished();
  Ilqr<3> solver(model, QuadraticCost<6, 3>::terminal_and_effort(target, 1e-4), 1e-3, 500);
  ClearanceLagrangian<3, 1> al(chain, Constraint<1>::paper_surface(), SurfaceClearanceSettings{1e3, 5e-4, 0.15}, {},
                               1e-3, 500);
  solver.set_running_penalty(&al);
  int solves = 0;
  const auto count = [&](const IlqrResult<6, 3>&, const ClearanceLagrangianOutcome&) { ++solves; };
  const ClearanceLagrangianOutcome first = solve_with_clearance(solver, al, x0, count);
  REQUIRE(first.satisfied);
  REQUIRE(first.updates >= 1);  // the loop ran its updates
  const long before = test::allocation_count();
  const ClearanceLagrangianOutcome again = solve_with_clearance(solver, al, x0, count);
  CHECK(test::allocation_count() - before == 0);
  CHECK(again.inner_iterations == first.inner_iterations);  // the same loop, from zero controls again
  CHECK(solves == first.inner_solves + again.inner_solves);
}
