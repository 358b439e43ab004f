// Receding-horizon re-planning of the free phase (issue 15, item 4): the iLQR's tail re-solve
// (IlqrSolver::resolve_from) and the task's re-planning law (free_phase.replan_every).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "finger_lq/task.hpp"
#include "support/allocation_counter.hpp"
#include "support/paper_fixtures.hpp"
#include "task/run_task_fixed.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using finger_lq::test::kDeg;

namespace {

//! The paper task's free phase (eq. 53 with the clearance penalty of TaskConfig::paper()): 500 steps of 1 ms
//! from the start posture to (theta0, 0).
struct PaperFreePhase {
  Chain<3> chain{ChainParams::paper()};
  EulerChainModel<3> model{chain};
  Vec<6> x0 = test::at_rest(test::paper_start());
  QuadraticCost<6, 3> cost = QuadraticCost<6, 3>::terminal_and_effort(test::at_rest(test::paper_theta0()), 1e-4, 1);
  SurfaceClearance<3, 1> clearance{chain, Constraint<1>::paper_surface(), {1e3, 5e-4, 0.15}, 1e-3, 500};
  Ilqr<3> solver;
  explicit PaperFreePhase(IlqrMode mode = IlqrMode::Robust) : solver(model, cost, 1e-3, 500, settings(mode)) {
    solver.set_running_penalty(&clearance);
  }
  static IlqrSettings settings(IlqrMode mode) {
    IlqrSettings s;
    s.mode = mode;
    s.max_iterations = 200;  // the task's free_phase.max_iterations
    return s;
  }

  //! The tail cost of u_k0.. rolled out from x under the law u_k - K_k (x - x_k) of `law` (x, u, K), computed
  //! here, not by the solver: explicit Euler steps of the model, the quadratic running cost plus dt times the
  //! penalty at the absolute step k, and the terminal cost.
  double law_tail_cost(const IlqrResult<6, 3>& law, int k0, Vec<6> x) const {
    const double dt = 1e-3;
    double J = 0;
    Vec<6> next;
    for (int k = k0; k < 500; ++k) {
      const Vec<3> u = law.u[k] - law.K[k] * (x - law.x[k]);
      J += cost.running(x, u, dt) + dt * clearance.value(x, k);
      model.step(x, u, dt, next);
      x = next;
    }
    return J + cost.terminal(x);
  }
  //! The same for open-loop controls u_k0.. from x (their rollout).
  double open_loop_tail_cost(const std::vector<Vec<3>>& u, int k0, Vec<6> x) const {
    const double dt = 1e-3;
    double J = 0;
    Vec<6> next;
    for (int k = k0; k < 500; ++k) {
      J += cost.running(x, u[k], dt) + dt * clearance.value(x, k);
      model.step(x, u[k], dt, next);
      x = next;
    }
    return J + cost.terminal(x);
  }
};

double max_abs_diff(const std::vector<Vec<3>>& a, const std::vector<Vec<3>>& b, int from) {
  double d = 0;
  for (std::size_t k = static_cast<std::size_t>(from); k < a.size(); ++k) d = std::max(d, (a[k] - b[k]).cwiseAbs().maxCoeff());
  return d;
}

}  // namespace

TEST_CASE("TheTailResolveFromThePlansOwnStateReturnsThePlan") {
  PaperFreePhase p;
  const IlqrResult<6, 3> plan = p.solver.solve(p.x0);  // a copy: the solver's result is overwritten below
  REQUIRE(plan.converged());
  for (int k0 : {1, 100, 250, 420, 499}) {
    const double J_tail = p.solver.tail_cost(k0, plan.x, plan.u);
    const auto& r = p.solver.resolve_from(k0, plan.x[static_cast<std::size_t>(k0)], 20);
    INFO("k0 = " << k0 << ": " << r.brief_report());
    // The warm start is the plan's law from the plan's own state, x - x_k = 0 at every step: the plan's tail bit for
    // bit (u_k - K_k 0 = u_k, the same model steps), so its cost is the plan's tail cost exactly (same sums).
    CHECK(r.cost_history.front() == J_tail);
    // The steps before k0 are kept as they were, bit for bit.
    for (int k = 0; k < k0; ++k) CHECK(r.u[static_cast<std::size_t>(k)] == plan.u[static_cast<std::size_t>(k)]);
    CHECK(r.x[static_cast<std::size_t>(k0)] == plan.x[static_cast<std::size_t>(k0)]);
    // The plan is optimal for the whole horizon, so (Bellman) its tail is optimal for the tail problem from its own
    // state: the re-solve stops there. Its steps can only lower the cost (the line search accepts no rise), by no
    // more than the plan's own stopping test left: a full step predicted at most cost_tolerance (1e-15) of J, or the
    // relative gradient was below 1e-9, i.e. a remaining reduction of the order of (1e-9)^2 relative. 1e-12 of J
    // covers both with three orders of margin.
    CHECK(r.status == IlqrStatus::Converged);
    CHECK(r.cost <= J_tail);
    CHECK(J_tail - r.cost <= 1e-12 * J_tail);
    // The controls then move by at most what that cost gap allows: near the optimum J - J* >= 1/2 du^T H du with the
    // Hessian H >= dt R = 1e-7 (Gauss-Newton: B^T S B + dt R, S >= 0), so |du|_inf <= sqrt(2 (J - J*) / (dt r)).
    // With the gap of the line above (<= 1e-12 J ~ 1e-21) that is ~1e-7 N m, against torques of ~1e-3 N m; the
    // bound is taken from the measured gap, times 10 for the quadratic model's error, plus 1e-15 N m of round-off.
    const double du_bound = 10 * std::sqrt(2 * std::max(0.0, J_tail - r.cost) / 1e-7) + 1e-15;
    CHECK(max_abs_diff(r.u, plan.u, k0) <= du_bound);
  }
}

TEST_CASE("AReplanFromAPerturbedStateIsNoWorseThanTheOldLaw") {
  // The measured state off the plan (as the simulation's RK4 finger, or a surface not where it was modelled, gives):
  // the re-plan's tail cost, computed here from its controls, is at most that of the old plan's feedback law rolled
  // out from the same state. Not a number: a comparison of two rollouts of the same cost. The costs computed here
  // and by the solver sum the same 500 - k0 terms in other expressions (Eigen's product kernels, the solver's
  // Q = 0 shortcut): they agree to ~sqrt(500) eps relative (~5e-15); 1e-12 relative is the bound with margin.
  // The regularised modes only: Theorem 1's paper mode takes every step without a line search (no monotonicity to
  // check), and with the clearance penalty its plan stops at the iteration limit (200) without converging.
  const auto close = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::abs(b); };
  for (IlqrMode mode : {IlqrMode::Robust, IlqrMode::Ddp}) {
    PaperFreePhase p(mode);
    const auto& plan = p.solver.solve(p.x0);
    INFO("mode " << std::string(to_string(mode)) << ": " << plan.brief_report());
    REQUIRE(plan.converged());
    const IlqrResult<6, 3> law = p.solver.result();  // the old plan and its law
    for (int k0 : {50, 200, 330}) {
      Vec<6> x = law.x[static_cast<std::size_t>(k0)];
      x.head<3>() += Vec<3>(0.5, -0.4, 0.3) * kDeg;  // half a degree per joint
      x.tail<3>() += Vec<3>(0.05, 0.1, -0.05);       // rad/s
      const double J_law = p.law_tail_cost(law, k0, x);
      double J_previous = J_law;
      for (int iterations : {1, 3, 10}) {
        PaperFreePhase q(mode);  // the old plan again (the same solve: the same law, bit for bit)
        q.solver.solve(q.x0);
        const auto& r = q.solver.resolve_from(k0, x, iterations);
        INFO(std::string(to_string(mode)) << ", k0 = " << k0 << ", " << iterations << " iterations: " << r.brief_report());
        const double J_replan = p.open_loop_tail_cost(r.u, k0, x);
        CHECK(close(r.cost, J_replan));  // the solver's tail cost is that of its controls' rollout from x
        CHECK(std::isfinite(J_replan));
        CHECK(close(r.cost_history.front(), J_law));  // its warm start is the old law rolled out from x
        CHECK(J_replan <= J_law * (1 + 1e-12));
        // Each accepted step lowers the cost, and 3 iterations continue the path of 1: monotone in the iterations.
        CHECK(J_replan <= J_previous * (1 + 1e-12));
        J_previous = J_replan;
      }
      CHECK(J_previous < J_law);  // ten iterations improve on the old law
    }
  }
}

TEST_CASE("AReplanMakesNoHeapAllocation") {
  for (IlqrMode mode : {IlqrMode::Robust, IlqrMode::Ddp, IlqrMode::Paper}) {
    PaperFreePhase p(mode);
    p.solver.solve(p.x0);
    Vec<6> x = p.solver.result().x[100];
    x[0] += 1e-3;
    const long before = test::allocation_count();
    double acc = 0;
    for (int k0 = 100; k0 < 500; k0 += 50) {
      acc += p.solver.resolve_from(k0, x, 3).cost;
      x = p.solver.result().x[static_cast<std::size_t>(k0 + 10)];
      x[1] -= 1e-4;
    }
    INFO("mode " << std::string(to_string(mode)));
    CHECK(test::allocation_count() - before == 0);
    // Theorem 1's step, taken whole without a line search, diverges from these states near the contact (from k0 =
    // 350 on its cost reaches 1e3 and then overflows); the regularised modes stay finite.
    if (mode != IlqrMode::Paper) CHECK(std::isfinite(acc));
  }
  // With control bounds (robust: the box QP in the backward pass).
  PaperFreePhase p;
  p.solver.set_control_bounds(Vec<3>::Constant(-0.05), Vec<3>::Constant(0.05));
  p.solver.solve(p.x0);
  const Vec<6> x = p.solver.result().x[200];
  const long before = test::allocation_count();
  const double J = p.solver.resolve_from(200, x, 3).cost;
  CHECK(test::allocation_count() - before == 0);
  CHECK(std::isfinite(J));
}

TEST_CASE("TheTasksReplanningLawMakesNoHeapAllocationPerStep") {
  // The simulation's free law with re-planning (FreePhaseMpc, as run_task builds it from the paper task), called at
  // every control step up to the switch from states off the plan: each due step re-plans and records its wall time
  // into buffers sized at construction. Nothing allocates (the paper task's n = 3, the library's compiled solver).
  const TaskConfig cfg = TaskConfig::paper();
  const detail::TaskSetting<3> s(cfg);
  const TaskProgress progress;
  detail::StageReporter report(progress);
  TaskResult res;
  const Vec<6> target = test::at_rest(test::paper_theta0());
  detail::FreePhaseProblem<3> problem(s, target);
  detail::plan_free_phase(problem, s, report, res);
  detail::FreePhaseMpc<3> mpc(problem.solver, 10, 1);
  const std::vector<Vec<6>> plan_x = problem.solver.result().x;  // copied outside the guard
  Vec<6> x;
  double acc = 0;
  const long before = test::allocation_count();
  for (int k = 0; k < s.k_switch; ++k) {
    x = plan_x[static_cast<std::size_t>(k)];
    x[0] += 1e-4;  // 0.006 deg off the plan
    acc += mpc.feedback(x, k).sum();
  }
  CHECK(test::allocation_count() - before == 0);
  CHECK(mpc.replans() == 34);  // k = 10, 20, ..., 340
  CHECK(mpc.failed() == 0);
  CHECK(std::isfinite(acc));
  TaskSummary sum;
  mpc.record(sum);
  CHECK(sum.mpc_replans == 34);
  CHECK(sum.time_replan_p50_s <= sum.time_replan_p99_s);
  CHECK(sum.time_replan_p99_s <= sum.time_replan_max_s);
}

TEST_CASE("BadResolveArgumentsAreNamed") {
  PaperFreePhase p;
  p.solver.solve(p.x0);
  const Vec<6> x = p.solver.result().x[10];
  CHECK_THROWS_WITH_AS(p.solver.resolve_from(500, x, 1), doctest::Contains("k0 must lie in [0, N - 1] = [0, 499]"),
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(p.solver.resolve_from(-1, x, 1), doctest::Contains("k0 must lie in"), InvalidArgument);
  CHECK_THROWS_WITH_AS(p.solver.resolve_from(10, x, 201), doctest::Contains("max_iterations must lie in [0, "),
                       InvalidArgument);
  Vec<6> bad = x;
  bad[2] = std::nan("");
  CHECK_THROWS_AS(p.solver.resolve_from(10, bad, 1), InvalidArgument);
  // A refused call changes nothing: a full solve afterwards is the plan again, from step 0.
  CHECK(p.solver.solve(p.x0).converged());
  CHECK(p.solver.settings().max_iterations == 200);
}

// ---- the task's re-planning (free_phase.replan_every)

namespace {
TaskConfig with_replanning(int every, int iterations) {
  TaskConfig c = TaskConfig::paper();
  c.free_replan_every = every;
  c.free_replan_iterations = iterations;
  return c;
}
}  // namespace

TEST_CASE("ThePaperTaskWithReplanningTouchesDownAndHoldsTheForceAndThePosture") {
  const TaskResult r = run_task(with_replanning(10, 2));
  const TaskSummary& s = r.summary;
  INFO("replans " << s.mpc_replans << ", p50 " << s.time_replan_p50_s << " s, final lambda " << s.final_lambda
                  << " N, posture " << s.final_posture_error_deg << " deg, peak " << s.peak_lambda << " N");
  // The task's own verdict: touched down and in contact at t_final, |lambda - 0.1| <= 0.01 N, posture within
  // 0.5 deg, never pulled (TaskOutcome).
  CHECK(s.outcome.succeeded());
  CHECK(r.ok());
  // One re-plan at every multiple of 10 control periods before the switch at step 350: k = 10, 20, ..., 340.
  CHECK(s.mpc_replans == 34);
  CHECK(s.mpc_failed_replans == 0);
  CHECK(s.mpc_replan_iterations >= 1);
  CHECK(s.mpc_replan_iterations <= 34 * 2);
  CHECK(s.time_replan_p50_s > 0);
  CHECK(s.time_replan_p50_s <= s.time_replan_p99_s);
  CHECK(s.time_replan_p99_s <= s.time_replan_max_s);
}

TEST_CASE("WithoutADueReplanTheTaskIsThePapersBitForBit") {
  // Re-plans every 400 periods: none is due before the switch (step 350), so the re-planning law is the plan's own
  // law u_k - K_k (x - x_k) throughout, and the series equals the paper task's exactly.
  const TaskResult paper = run_task(TaskConfig::paper());
  const TaskResult none = run_task(with_replanning(400, 2));
  CHECK(none.summary.mpc_replans == 0);
  CHECK(std::isnan(none.summary.time_replan_p50_s));
  REQUIRE(none.series.rows() == paper.series.rows());
  CHECK(none.series == paper.series);
}

TEST_CASE("ReplanningOnANearerSurfaceStillHoldsTheForce") {
  // The real surface 2 mm nearer than modelled (issue 15's case), with contact sensing: the re-plans from the
  // measured state do not undo what sensing does there (test_sensing.cpp's SensingHoldsTheForceOnANearerSurface...,
  // the same criteria): the force at t_final within the task's 0.01 N, no pulling, a peak of at most 0.15 N. The
  // posture is not asserted: the contact law's equilibrium moved to the touched surface (sensed_contact.hpp), 0.50 deg
  // from theta0 here.
  TaskConfig c = with_replanning(10, 2);
  c.surface_shift = -2e-3;
  c.contact_switch = ContactSwitch::TouchdownOrTime;
  const TaskResult r = run_task(c);
  INFO("peak " << r.summary.peak_lambda << " N, final " << r.summary.final_lambda << " N, posture "
                << r.summary.final_posture_error_deg << " deg: " << r.summary.outcome.failure());
  CHECK(std::abs(r.summary.final_lambda - 0.1) <= r.config.success_lambda_tolerance);
  CHECK(r.summary.pulling_samples == 0);
  CHECK(r.summary.peak_lambda <= 0.15);
  CHECK(r.summary.mpc_replans >= 1);
}

TEST_CASE("TheRunTimeSizedPathReplansAsTheFixedOne") {
  // run_task takes the fixed-size engine for 3 links; the run-time sized one (any other n) runs the same re-plans.
  // Same algorithm, different Eigen kernels: the figures agree to round-off carried through a 600-step simulation
  // (1e-9 N of 0.1 N, 1e-6 deg: six orders above the double's eps times the ~1e3 steps' growth seen in the
  // paper task's fixed/dynamic comparison, and far below the success tolerances 0.01 N and 0.5 deg).
  const TaskConfig c = with_replanning(10, 2);
  const TaskResult fixed = detail::run_task_fixed<3>(c, {});
  const TaskResult dynamic = detail::run_task_fixed<Dynamic>(c, {});
  CHECK(dynamic.summary.mpc_replans == fixed.summary.mpc_replans);
  CHECK(dynamic.summary.mpc_replan_iterations == fixed.summary.mpc_replan_iterations);
  CHECK(std::abs(dynamic.summary.final_lambda - fixed.summary.final_lambda) <= 1e-9);
  CHECK(std::abs(dynamic.summary.final_posture_error_deg - fixed.summary.final_posture_error_deg) <= 1e-6);
  CHECK(std::abs(dynamic.summary.contact_time - fixed.summary.contact_time) <= 1e-9);
}

TEST_CASE("ReplanningKeysAreRefusedWhereTheyCannotRun") {
  const auto field_of = [](const TaskConfig& c) {
    try {
      run_task(c);
    } catch (const InvalidArgument& e) {
      return std::string(e.field());
    }
    return std::string("no error");
  };
  TaskConfig c = with_replanning(-1, 2);
  CHECK(field_of(c) == "free_phase.replan_every");
  c = with_replanning(10, 0);
  CHECK(field_of(c) == "free_phase.replan_iterations");
  c = with_replanning(10, 201);  // above free_phase.max_iterations (200)
  CHECK(field_of(c) == "free_phase.replan_iterations");
  c = with_replanning(10, 2);
  c.friction = 0.5;
  CHECK(field_of(c) == "free_phase.replan_every");
  c = with_replanning(10, 2);
  c.actuator_time_constant = 0.04;
  CHECK(field_of(c) == "free_phase.replan_every");
}
