// The run-time-sized (Dynamic) engine's real-time paths make no heap allocation after their setup, as the
// fixed-size ones (test_no_malloc*.cpp; issue 17, item 1): the model's calls, a warm re-solve of Ilqr<Dynamic>
// (the Python Ilqr's engine = "dynamic") and the steps of HybridSimulator<Dynamic, Dynamic> (Python's simulate),
// counted by the replaced malloc (support/allocation_counter.hpp) in the library's compiled Dynamic code. And
// their results equal the fixed-size engine's for the paper's finger (n = 3), to round-off.
#include <algorithm>
#include <cmath>
#include <tuple>
#include <type_traits>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"
#include "support/allocation_counter.hpp"
#include "support/paper_fixtures.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using finger_lq::test::kDeg;

namespace {

// The Dynamic engine computes the fixed one's formulas in another round-off: products by Eigen's run-time-sized
// kernels in other summation orders, cost sums by detail::quadratic_form (a few ulps each; M^-1 is the same
// closed form for n = 3, BoundedSpdSolver). A solve carries these through every rollout and backward pass, and
// its cost is stationary at the optimum, so J pins the controls only to about sqrt(dJ/J) |u|, dJ/J the round-off
// of J (sqrt(N + 1) eps ~ 5e-15 for N = 500): ~1e-7 relative. Where the two solves stop after the same iteration
// (robust, ddp: checked) they land much closer (measured 1.5e-11 and 5e-10 relative): kControlRoundOff = 1e-8.
// Paper mode takes every step, noise-level ones included, and stops on the gradient test, which at round-off
// falls on different iterations (measured 15 against 23): its stop is only within the sqrt bound (measured
// 5.2e-8): kPaperControlRoundOff = 1e-6. The costs: J's round-off times a few (measured <= 2.3e-14): 1e-12.
constexpr double kControlRoundOff = 1e-8, kPaperControlRoundOff = 1e-6, kCostRoundOff = 1e-12;

ChainParams params_of(int n) { return n == 3 ? ChainParams::paper() : ChainParams::uniform(n); }

//! The free phase of resolve_check.hpp at a run-time size: the paper's move for n = 3, a curl otherwise.
struct FreePhase {
  VecX x0, target;
  explicit FreePhase(int n) : x0(VecX::Zero(2 * n)), target(VecX::Zero(2 * n)) {
    x0.head(n).setConstant(30 * kDeg);
    target.head(n).setConstant(25 * kDeg);
    if (n == 3) {
      x0.head(3) << 78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg;
      target.head(3) << 60 * kDeg, 30 * kDeg, 36.8699 * kDeg;
    }
  }
};

void check_dynamic_resolve_allocates_nothing(int n, IlqrMode mode) {
  const Chain<Dynamic> chain(params_of(n));
  const EulerChainModel<Dynamic> model(chain);
  const FreePhase P(n);
  const auto cost = QuadraticCost<Dynamic, Dynamic>::terminal_and_effort(P.target, 1e-4);
  IlqrSettings s;
  s.mode = mode;
  s.max_iterations = 5;  // the guard covers whole iterations; convergence is not the point here
  Ilqr<Dynamic> solver(model, cost, 1e-3, 100, s);
  solver.solve(P.x0);                                // first solve: sizes settle
  const std::vector<VecX> u_warm = solver.result().u;  // a warm start, copied outside the guard
  const long before = test::allocation_count();
  const auto& r1 = solver.solve(P.x0);          // cold re-solve
  const auto& r2 = solver.solve(P.x0, u_warm);  // warm start from a sequence
  const auto& r3 = solver.resolve(P.x0);        // warm start from the last solution
  const long news = test::allocation_count() - before;
  INFO("n = " << n << ", mode " << int(mode));
  CHECK(news == 0);
  CHECK(r1.trace.size() >= 1);
  CHECK(std::isfinite(r2.cost + r3.cost));
}

}  // namespace

TEST_CASE("DynamicModelCallsMakeNoHeapAllocation") {
  for (int n : {3, 6, 12}) {
    const Chain<Dynamic> chain(params_of(n));
    const auto line = Constraint<Dynamic>::line(Vec2(1, 0), 0.05);
    const VecX x = VecX::Constant(2 * n, 0.3), u = VecX::Constant(n, 0.01), lambda = VecX::Constant(1, 0.1);
    MatX Fx(2 * n, 2 * n), Fu(2 * n, n), Fl(2 * n, 1);  // the Jacobians' storage, sized by the caller
    auto calls = [&] {
      double acc = chain.mass_matrix(x.head(n)).sum();
      acc += chain.coriolis(x.head(n), x.tail(n)).sum();
      acc += chain.jacobian(x.head(n)).sum();
      acc += free_dynamics(chain, x, u, &Fx, &Fu).sum() + Fx.sum() + Fu.sum();
      acc += constrained_dynamics(chain, line, x, u, lambda, &Fx, &Fu, &Fl).sum();
      acc += contact_dynamics(chain, line, x, u).lambda.sum();
      return acc;
    };
    calls();  // setup: the process's first run-time-sized calls make a few one-time allocations
    const test::AllocationWindow window;
    const double acc = calls();
    const long made = window.made();  // before INFO, which allocates its own record the first time
    INFO("n = " << n);
    CHECK(made == 0);
    CHECK(std::isfinite(acc));
  }
}

TEST_CASE("DynamicWarmResolveMakesNoHeapAllocation") {
  for (IlqrMode m : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) check_dynamic_resolve_allocates_nothing(3, m);
  check_dynamic_resolve_allocates_nothing(6, IlqrMode::Robust);
  check_dynamic_resolve_allocates_nothing(12, IlqrMode::Robust);
}

TEST_CASE("AChainLongerThanTheDynamicBoundIsRefusedNamingItsField") {
  try {
    const Chain<Dynamic> chain(ChainParams::uniform(kMaxDynamicJoints + 1));
    FAIL("a chain of kMaxDynamicJoints + 1 links was accepted");
  } catch (const InvalidArgument& e) {
    CHECK(e.field() == "params.lengths");
  }
  CHECK(Chain<Dynamic>(ChainParams::uniform(kMaxDynamicJoints)).dof() == kMaxDynamicJoints);
}

TEST_CASE("DynamicIlqrSolvesThePaperFreePhaseAsTheFixedSizeOne") {
  // The paper's free phase (eq. 53, N = 500, from zero torque), each mode, by the two engines.
  const Chain<3> chain3(ChainParams::paper());
  const Chain<Dynamic> chainx(ChainParams::paper());
  const FreePhase P(3);
  const Vec<6> x0 = P.x0, target = P.target;
  for (IlqrMode mode : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp}) {
    IlqrSettings s;
    s.mode = mode;
    Ilqr<3> fixed(EulerChainModel<3>(chain3), QuadraticCost<6, 3>::terminal_and_effort(target, 1e-4), 1e-3, 500, s);
    Ilqr<Dynamic> dynamic(EulerChainModel<Dynamic>(chainx),
                          QuadraticCost<Dynamic, Dynamic>::terminal_and_effort(P.target, 1e-4), 1e-3, 500, s);
    const auto& r3 = fixed.solve(x0);
    const auto& rx = dynamic.solve(P.x0);
    double du = 0, umax = 0;
    for (int k = 0; k < 500; ++k) {
      du = std::max(du, (r3.u[k] - Vec<3>(rx.u[k])).cwiseAbs().maxCoeff());
      umax = std::max(umax, r3.u[k].cwiseAbs().maxCoeff());
    }
    const double dcost = std::abs(rx.cost - r3.cost) / r3.cost;
    MESSAGE("mode " << int(mode) << ": iterations " << r3.iterations << " / " << rx.iterations << ", cost rel diff "
                 << dcost << ", control diff " << du / umax << " of max |u| " << umax);
    CHECK(rx.status == r3.status);
    CHECK(rx.converged());
    CHECK(dcost <= kCostRoundOff);  // the tolerances: see kControlRoundOff
    if (mode == IlqrMode::Paper) {
      CHECK(du <= kPaperControlRoundOff * umax);
    } else {
      CHECK(rx.iterations == r3.iterations);
      CHECK(du <= kControlRoundOff * umax);
    }
  }
}

// ---------------------------------------------------------------- simulator steps

namespace {
//! The step-wise loop of a fixed-rate controller on the paper's task, the fixed-size simulator and the
//! run-time-sized one side by side under the same torque (press_pull_press of the fixed state: touchdown,
//! contact, a unilateral liftoff and re-contact). Counts the Dynamic steps' allocations, every step's, those
//! that record a contact event into the reserved events vector included (event_steps counts these); returns
//! the largest state difference between the two simulators, relative to the state's size.
template <int M>
double lockstep(ContactModel model, long& dynamic_allocations, int& event_steps, int& events_fixed,
                int& events_dynamic) {
  using Sim3 = HybridSimulator<3, 1>;
  using SimX = HybridSimulator<Dynamic, M>;
  SimSettings s;
  s.contact_model = model;
  s.t_final = 1.0;
  const Sim3 sim3(test::paper_chain(), test::paper_surface(), s);
  const SimX simx(Chain<Dynamic>(ChainParams::paper()), Constraint<M>::paper_surface(), s);
  typename Sim3::Events ev3;
  typename SimX::Events evx;
  ev3.reserve(16);
  evx.reserve(16);
  const Vec<6> x0 = test::at_rest(test::paper_start());
  auto st3 = sim3.initial_state(x0);
  auto stx = simx.initial_state(VecX(x0));
  Sample<Dynamic, M> smp;
  smp.reset(3, 1);
  VecX taux = VecX::Zero(3);
  double worst = 0;
  dynamic_allocations = 0;
  event_steps = 0;
  for (int k = 0; k < sim3.steps(); ++k) {
    const Vec<3> tau = test::press_pull_press(st3.x, k * s.dt, k);
    taux = tau;  // same size: no reallocation
    REQUIRE(sim3.step(st3, tau, 0, ev3) == SimStatus::Ok);
    const std::size_t before_events = evx.size();
    const long before = test::allocation_count();
    const SimStatus status = simx.step(stx, taux, 0, evx);
    const bool sampled = simx.sample(stx, taux, 0, smp);
    const long made = test::allocation_count() - before;
    REQUIRE(status == SimStatus::Ok);
    REQUIRE(sampled);
    dynamic_allocations += made;
    if (evx.size() != before_events) ++event_steps;
    worst = std::max(worst, (st3.x - Vec<6>(stx.x)).cwiseAbs().maxCoeff() / std::max(1.0, st3.x.cwiseAbs().maxCoeff()));
  }
  events_fixed = static_cast<int>(ev3.size());
  events_dynamic = static_cast<int>(evx.size());
  return worst;
}
}  // namespace

TEST_CASE("DynamicSimulatorStepsMakeNoHeapAllocationAndFollowTheFixedSizeOne") {
  for (ContactModel model : {ContactModel::Bilateral, ContactModel::Unilateral}) {
    long made = -1, made1 = -1;
    int event_steps = 0, e3 = 0, ex = 0, event_steps1 = 0, e31 = 0, ex1 = 0;
    const double diff = lockstep<Dynamic>(model, made, event_steps, e3, ex);  // Python's sizes
    const double diff1 = lockstep<1>(model, made1, event_steps1, e31, ex1);
    INFO("contact model " << int(model) << ": " << e3 << " events, " << event_steps << " event steps, state diff "
                          << diff << " / " << diff1);
    CHECK(made == 0);  // every step, the event steps included
    CHECK(made1 == 0);
    CHECK(event_steps >= 1);  // an event step was counted: the zeros above are not vacuous
    CHECK(event_steps1 >= 1);
    CHECK(e3 >= 1);
    CHECK(ex == e3);
    CHECK(ex1 == e3);
    CHECK(event_steps <= ex);
    CHECK(event_steps1 <= ex1);
    // Same formulas on the same torques, different round-off: the fixed-size kernels against Eigen's
    // run-time-sized ones (LLT of M, products; other summation orders), a few ulps of the O(1) state per
    // evaluation, which the stable closed loop does not grow (measured: 1.2e-15 to 1.5e-15 over the 1000 steps).
    // The event locator brackets each touchdown and liftoff to event_tolerance = 1e-9 s; a round-off difference
    // in Phi that moved a bracket by its width would leave a state difference of 1e-9 s times the speeds at the
    // event (<~ 1 rad/s) without anything being wrong: 1e-8 allows for that, and still catches a real divergence.
    CHECK(diff <= 1e-8);
    CHECK(diff1 <= 1e-8);
  }
}

TEST_CASE("ARunTimeSizedSampleIsBoundedAndRefusesASizeBeyondItsBound") {
  // The fixed-size engine's records are the very types they were (its code and outputs unchanged)...
  static_assert(std::is_same_v<JointVec<3>, Vec<3>> && std::is_same_v<ConstraintVec<1>, Vec<1>> &&
                std::is_same_v<ConstraintVec<2>, Vec<2>>);
  static_assert(std::is_same_v<decltype(Sample<3, 1>::theta), Vec<3>> &&
                std::is_same_v<decltype(ContactEvent<3, 1>::impulse), Vec<1>>);
  // ...and the run-time-sized ones hold stack storage bounded by kMaxDynamicJoints joints and 2 constraints.
  static_assert(decltype(Sample<Dynamic, Dynamic>::theta)::MaxRowsAtCompileTime == kMaxDynamicJoints &&
                decltype(Sample<Dynamic, Dynamic>::lambda)::MaxRowsAtCompileTime == 2 &&
                decltype(ContactEvent<Dynamic, Dynamic>::phidot_before)::MaxRowsAtCompileTime == 2);
  Sample<Dynamic, Dynamic> s;
  {
    const test::AllocationWindow window;
    s.reset(kMaxDynamicJoints, 2);  // the largest sizes fit, on the stack
    ContactEvent<Dynamic, Dynamic> ev;
    ev.impulse.setZero(2);
    ev.before = s;
    ev.after = s;
    const ContactEvent<Dynamic, Dynamic> copy = ev;  // as HybridSimulator::push records it
    const long made = window.made();
    CHECK(made == 0);
    CHECK(copy.before.theta.size() == kMaxDynamicJoints);
  }
  for (const auto& [n, m, field] : {std::tuple{kMaxDynamicJoints + 1, 1, "n"}, std::tuple{3, 3, "m"}}) {
    try {
      s.reset(n, m);
      FAIL("Sample::reset accepted n = " << n << ", m = " << m);
    } catch (const InvalidArgument& e) {
      CHECK(e.field() == field);
    }
  }
  Sample<3, 1> fixed;
  CHECK_THROWS_AS(fixed.reset(4, 1), InvalidArgument);  // a fixed size takes exactly its own n, m
  fixed.reset(3, 1);
  CHECK(std::isnan(fixed.theta[2]));
}
