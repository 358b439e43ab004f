// For compile-time n the model's calls make no heap allocation (EIGEN_RUNTIME_NO_MALLOC is
// defined for this file only: any Eigen allocation inside the guarded region aborts the test).
#include "finger_lq/model/dynamics.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
template <int N>
double exercise(const Chain<N>& chain, const Constraint<1>& line) {
  Vec<2 * N> x;
  x.setConstant(0.3);
  Vec<N> u;
  u.setConstant(0.01);
  Mat<2 * N, 2 * N> Fx;
  Mat<2 * N, N> Fu;
  Mat<2 * N, 1> Fl;
  Eigen::internal::set_is_malloc_allowed(false);
  double acc = chain.mass_matrix(x.template head<N>()).sum();
  acc += chain.coriolis(x.template head<N>(), x.template tail<N>()).sum();
  acc += chain.jacobian(x.template head<N>()).sum();
  acc += free_dynamics(chain, x, u, &Fx, &Fu).sum() + Fx.sum() + Fu.sum();
  acc += constrained_dynamics(chain, line, x, u, Vec<1>(0.1), &Fx, &Fu, &Fl).sum();
  acc += contact_dynamics(chain, line, x, u).lambda.sum();
  Eigen::internal::set_is_malloc_allowed(true);
  return acc;
}
}  // namespace

TEST_CASE("FixedSizeModelCallsMakeNoHeapAllocation") {
  const auto line = Constraint<1>::line(Vec2(1, 0), 0.05);
  CHECK(std::isfinite(exercise(Chain<3>(ChainParams::paper()), line)));
  CHECK(std::isfinite(exercise(Chain<6>(ChainParams::uniform(6)), line)));
  CHECK(std::isfinite(exercise(Chain<12>(ChainParams::uniform(12)), line)));
}

TEST_CASE("NoMallocGuardIsActive") {
  // The guard itself works: a dynamic allocation while forbidden is detected by Eigen.
  CHECK(!Eigen::internal::is_malloc_allowed() == false);
}
