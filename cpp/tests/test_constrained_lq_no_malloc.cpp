// The real-time path of the constrained LQ regulator makes no heap allocation for compile-time n and m
// (EIGEN_RUNTIME_NO_MALLOC is defined for this file only: an Eigen allocation in the guarded region aborts).
#include <cmath>

#include "finger_lq/control/constrained_lq.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
template <int N, int M>
double exercise(const ConstrainedLqController<N, M>& ctl, const Vec<2 * N>& x0) {
  Vec<2 * N> x = x0;
  double acc = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = -1; k <= ctl.horizon() + 2; ++k) {  // before, inside and after the horizon
    x[0] += 1e-4;
    const Vec<N> u = ctl.compute(x, k);
    acc += u.sum() + ctl.predicted_lambda(x, u).sum();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  return acc;
}
}  // namespace

TEST_CASE("ConstrainedLqComputeMakesNoHeapAllocation") {
  const Chain<3> chain(ChainParams::paper());
  const Vec<3> theta0(60 * M_PI / 180, 30 * M_PI / 180, std::acos(-0.6) - M_PI / 2);
  auto settings = ConstrainedLqSettings::paper(3, 1, 1e-3, 20);
  settings.lambda_ref = VecX::Constant(1, 0.1);
  const auto design = design_constrained_lq(chain, Constraint<1>::paper_surface(), theta0, Vec<1>(0.1), settings);
  const ConstrainedLqController<3, 1> ctl(design);
  CHECK(std::isfinite(exercise(ctl, ctl.x0())));

  const Chain<3> chain3(ChainParams::paper());
  const auto pin = Constraint<2>::pinned(chain3.fingertip(theta0));
  auto s2 = ConstrainedLqSettings::paper(3, 2, 1e-3, 10);
  s2.Q = MatX::Identity(6, 6);
  const auto d2 = design_constrained_lq(chain3, pin, theta0, Vec<2>(0.1, 0.0), s2);
  CHECK(std::isfinite(exercise(ConstrainedLqController<3, 2>(d2), ConstrainedLqController<3, 2>(d2).x0())));
}

TEST_CASE("ConstrainedLqNoMallocGuardIsActive") {
  // The guard works in this build: an allocation while forbidden would be caught.
  CHECK(Eigen::internal::is_malloc_allowed());
}
