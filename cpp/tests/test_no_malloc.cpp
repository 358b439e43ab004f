// The real-time paths make no heap allocation for compile-time sizes: the model's calls, the
// constrained LQ regulator's compute() and the simulator's step loop (the iLQR's re-solve and its
// feedback policy: test_no_malloc_ilqr.cpp, test_no_malloc_long_chain.cpp; three files so that the
// two cores compile them side by side). The counting allocator of support/allocation_counter.hpp
// replaces malloc and operator new for this executable, so every allocation inside a window is seen:
// Eigen's, std::vector growth, std::string building, in the library's own compiled code (n = 3) and in
// the sizes this file instantiates (n = 6, 12).
#include <cmath>
#include <vector>

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"
#include "support/allocation_counter.hpp"
#include "support/paper_fixtures.hpp"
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
  const test::AllocationWindow window;
  double acc = chain.mass_matrix(x.template head<N>()).sum();
  acc += chain.coriolis(x.template head<N>(), x.template tail<N>()).sum();
  acc += chain.jacobian(x.template head<N>()).sum();
  acc += free_dynamics(chain, x, u, &Fx, &Fu).sum() + Fx.sum() + Fu.sum();
  acc += constrained_dynamics(chain, line, x, u, Vec<1>(0.1), &Fx, &Fu, &Fl).sum();
  acc += contact_dynamics(chain, line, x, u).lambda.sum();
  CHECK(window.made() == 0);
  return acc;
}
}  // namespace

TEST_CASE("FixedSizeModelCallsMakeNoHeapAllocation") {
  const auto line = Constraint<1>::line(Vec2(1, 0), 0.05);
  CHECK(std::isfinite(exercise(Chain<3>(ChainParams::paper()), line)));
  CHECK(std::isfinite(exercise(Chain<6>(ChainParams::uniform(6)), line)));
  CHECK(std::isfinite(exercise(Chain<12>(ChainParams::uniform(12)), line)));
}

TEST_CASE("TheCounterSeesEigenAndStandardLibraryAllocations") {
  // The windows above could not fail if the counter missed Eigen's aligned malloc: it does not.
  if (!test::malloc_is_counted()) {  // under AddressSanitizer, which owns malloc
    MESSAGE("malloc is not counted in this build: only operator new");
    return;
  }
  const test::AllocationWindow window;
  const MatX m = MatX::Identity(7, 7);  // Eigen's aligned allocation (malloc, not operator new)
  std::vector<int> v(10);               // operator new
  CHECK(window.made() == 2);
  CHECK(m.trace() + v.size() == 17);
}

// ---------------------------------------------------------------- constrained LQ controller

namespace {
template <int N, int M>
double exercise_controller(const ConstrainedLqController<N, M>& ctl, const Vec<2 * N>& x0) {
  Vec<2 * N> x = x0;
  double acc = 0;
  const test::AllocationWindow window;
  for (int k = -1; k <= ctl.horizon() + 2; ++k) {  // before, inside and after the horizon
    x[0] += 1e-4;
    const Vec<N> u = ctl.compute(x, k);
    acc += u.sum() + ctl.predicted_lambda(x, u).sum();
  }
  CHECK(window.made() == 0);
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
  CHECK(std::isfinite(exercise_controller(ctl, ctl.x0())));

  const Chain<3> chain3(ChainParams::paper());
  const auto pin = Constraint<2>::pinned(chain3.fingertip(theta0));
  auto s2 = ConstrainedLqSettings::paper(3, 2, 1e-3, 10);
  s2.Q = MatX::Identity(6, 6);
  const auto d2 = design_constrained_lq(chain3, pin, theta0, Vec<2>(0.1, 0.0), s2);
  CHECK(std::isfinite(exercise_controller(ConstrainedLqController<3, 2>(d2), ConstrainedLqController<3, 2>(d2).x0())));
}

// ---------------------------------------------------------------- simulator step loop

TEST_CASE("TheStepLoopMakesNoHeapAllocation") {
  using namespace finger_lq::test;
  using Sim3 = HybridSimulator<3, 1>;
  // run() after prepare(): touchdown, impact, contact, unilateral liftoff and re-contact all
  // inside the window (the policy is allocation-free itself: no Constraint built in it).
  auto policy = press_pull_press;
  for (bool start_in_contact : {false, true}) {
    SimSettings s;
    s.contact_model = ContactModel::Unilateral;
    s.start_in_contact = start_in_contact;
    s.t_final = 1.0;
    const Sim3 sim(paper_chain(), paper_surface(), s);
    Sim3::TrajectoryT tr;
    sim.prepare(tr);
    const Vec<6> x0 = at_rest(start_in_contact ? paper_theta0() : paper_start());
    const long before = test::allocation_count();
    const SimStatus status = sim.run(x0, policy, tr);
    const long made = test::allocation_count() - before;
    CHECK(status == SimStatus::Ok);
    CHECK(made == 0);
    CHECK(!tr.events.empty());
    MESSAGE(tr.brief_report());
  }
  // The step-wise API of a fixed-rate loop, likewise.
  const Sim3 sim(paper_chain(), paper_surface());
  Sim3::Events events;
  events.reserve(8);
  auto st = sim.initial_state(at_rest(paper_start()));
  Sample<3, 1> smp;
  smp.reset(3, 1);
  const long before = test::allocation_count();
  bool ok = true;
  for (int k = 0; k < sim.steps(); ++k) {
    const Vec<3> tau = PdPress()(st.x, k * 1e-3, k);
    ok &= sim.step(st, tau, 0, events) == SimStatus::Ok;
    ok &= sim.sample(st, tau, 0, smp);
  }
  CHECK(test::allocation_count() - before == 0);
  CHECK(ok);
  CHECK(events.size() == 1);
}
