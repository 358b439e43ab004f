#pragma once
// A warm iLQR re-solve of the same size makes no heap allocation: the check shared by
// test_no_malloc_ilqr.cpp (n = 3, 6) and test_no_malloc_long_chain.cpp (n = 12), which are two files so
// that the two sizes compile side by side. Needs the counting allocator linked (allocation_counter.hpp).
#include <cmath>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "support/allocation_counter.hpp"
#include "support/paper_fixtures.hpp"
#include "test_utils.hpp"

namespace finger_lq::test {

template <int N>
inline void check_resolve_allocates_nothing(IlqrMode mode, bool bounds, bool clearance = false) {
  const Chain<N> chain(N == 3 ? ChainParams::paper() : ChainParams::uniform(N));
  const EulerChainModel<N> model(chain);
  Vec<2 *N> x0 = Vec<2 * N>::Zero(), target = Vec<2 * N>::Zero();
  x0.template head<N>().setConstant(30 * kDeg);
  target.template head<N>().setConstant(25 * kDeg);
  if (N == 3) {
    x0.template head<3>() << 78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg;
    target.template head<3>() << 60 * kDeg, 30 * kDeg, 36.8699 * kDeg;
  }
  const auto cost = QuadraticCost<2 * N, N>::terminal_and_effort(target, 1e-4);
  IlqrSettings s;
  s.mode = mode;
  s.max_iterations = 5;  // the guard covers whole iterations; convergence is not the point here
  Ilqr<N> solver(model, cost, 1e-3, 100, s);
  if (bounds) solver.set_control_bounds(Vec<N>::Constant(-0.005), Vec<N>::Constant(0.005));
  // The surface-clearance running penalty (the paper task's free phase), active near the end.
  const SurfaceClearance<N, 1> penalty(chain, Constraint<1>::paper_surface(), {1e4, 1e-3, 0.05}, 1e-3, 100);
  if (clearance) solver.set_running_penalty(&penalty);
  solver.solve(x0);                                      // first solve: sizes settle
  const std::vector<Vec<N>> u_warm = solver.result().u;  // a warm start, copied outside the guard
  const long before = test::allocation_count();
  const auto& r1 = solver.solve(x0);          // cold re-solve
  const auto& r2 = solver.solve(x0, u_warm);  // warm start from a sequence
  const auto& r3 = solver.resolve(x0);        // warm start from the last solution
  const long news = test::allocation_count() - before;
  INFO("N = " << N << ", mode " << to_string(mode) << ", bounds " << bounds << ", clearance " << clearance);
  CHECK(news == 0);
  CHECK(r1.trace.size() >= 1);
  CHECK(std::isfinite(r2.cost + r3.cost));
}
}  // namespace finger_lq::test
