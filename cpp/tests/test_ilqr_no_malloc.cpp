// A warm re-solve of the same size and the feedback policy make no heap allocation for fixed N.
// EIGEN_RUNTIME_NO_MALLOC is defined for this file (Eigen aborts on an allocation while it is
// forbidden), and the global operator new is replaced by a counting one, which also catches
// std::vector growth and std::string building.
#include <atomic>
#include <cstdlib>
#include <new>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "test_utils.hpp"

namespace {
std::atomic<long> g_news{0};
}
void* operator new(std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace finger_lq;

namespace {
const double deg = M_PI / 180.0;

template <int N>
void check_resolve_allocates_nothing(IlqrMode mode, bool bounds, bool clearance = false) {
  const Chain<N> chain(N == 3 ? ChainParams::paper() : ChainParams::uniform(N));
  const EulerChainModel<N> model(chain);
  Vec<2 * N> x0 = Vec<2 * N>::Zero(), target = Vec<2 * N>::Zero();
  x0.template head<N>().setConstant(30 * deg);
  target.template head<N>().setConstant(25 * deg);
  if (N == 3) {
    x0.template head<3>() << 78.41 * deg, 28.04 * deg, 28.09 * deg;
    target.template head<3>() << 60 * deg, 30 * deg, 36.8699 * deg;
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
  solver.solve(x0);                                             // first solve: sizes settle
  const std::vector<Vec<N>> u_warm = solver.result().u;        // a warm start, copied outside the guard
  const long before = g_news.load();
  Eigen::internal::set_is_malloc_allowed(false);
  const auto& r1 = solver.solve(x0);                           // cold re-solve
  const auto& r2 = solver.solve(x0, u_warm);                   // warm start from a sequence
  const auto& r3 = solver.resolve(x0);                         // warm start from the last solution
  Eigen::internal::set_is_malloc_allowed(true);
  const long news = g_news.load() - before;
  INFO("N = " << N << ", mode " << to_string(mode) << ", bounds " << bounds << ", clearance " << clearance);
  CHECK(news == 0);
  CHECK(r1.trace.size() >= 1);
  CHECK(std::isfinite(r2.cost + r3.cost));
}
}  // namespace

TEST_CASE("WarmResolveOfTheSameSizeMakesNoHeapAllocation") {
  for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) {
    check_resolve_allocates_nothing<3>(m, false);
    check_resolve_allocates_nothing<6>(m, false);
  }
  check_resolve_allocates_nothing<3>(IlqrMode::Robust, true);
  check_resolve_allocates_nothing<12>(IlqrMode::Robust, false);
  for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) check_resolve_allocates_nothing<3>(m, false, true);
}

TEST_CASE("FeedbackPolicyMakesNoHeapAllocation") {
  const Chain<3> chain(ChainParams::paper());
  const EulerChainModel<3> model(chain);
  const Vec<6> x0 = (Vec<6>() << 78.41 * deg, 28.04 * deg, 28.09 * deg, 0, 0, 0).finished();
  const Vec<6> target = (Vec<6>() << 60 * deg, 30 * deg, 36.8699 * deg, 0, 0, 0).finished();
  Ilqr<3> solver(model, QuadraticCost<6, 3>::terminal_and_effort(target, 1e-4), 1e-3, 50);
  IlqrPolicy<3> policy(solver.solve(x0));
  policy.set_control_bounds(Vec<3>::Constant(-1), Vec<3>::Constant(1));
  Vec<6> x = x0;
  Vec<3> u;
  const long before = g_news.load();
  Eigen::internal::set_is_malloc_allowed(false);
  double acc = 0;
  for (int k = 0; k < 60; ++k) {
    policy.feedback(x, k, u);
    acc += policy.feedback(x, k).sum() + policy.feedback_at_time(x, k * 1e-3).sum();
    x = x + 1e-3 * free_dynamics(chain, x, u);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(g_news.load() - before == 0);
  CHECK(std::isfinite(acc));
}

TEST_CASE("AllocationCounterIsActive") {
  const long before = g_news.load();
  std::vector<int>* v = new std::vector<int>(10);
  delete v;
  CHECK(g_news.load() - before >= 1);
}
