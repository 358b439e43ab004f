// The tapping task of section IV end to end (run_task): the paper's results with the force
// reference, the printed cost's loss of force, the switch before contact, the constraint held in
// contact, and bit-for-bit determinism. The README states the same tolerances.
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/sim/sample.hpp"
#include "finger_lq/task.hpp"
#include "support/series_column.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {
const double deg = M_PI / 180.0;

const TaskResult& paper_result() {
  static const TaskResult r = run_task(TaskConfig::paper());
  return r;
}
}  // namespace

TEST_CASE("PaperTaskReachesThePostureAndTheForce") {
  const TaskResult& r = paper_result();
  const TaskSummary& s = r.summary;
  INFO("ilqr " << to_string(s.ilqr_status) << " in " << s.ilqr_iterations << ", contact " << s.contact_time
               << " s, final lambda " << s.final_lambda << " N, posture error " << s.final_posture_error_deg << " deg");
  REQUIRE(r.ok());
  // README tolerances. Posture: the regulator's terminal cost (Qf = I against dt r2 = 1e-7 on torque) leaves
  // ~1e-3 deg at 600 ms; 0.01 deg is 10x that and 100x below the printed figures' resolution.
  CHECK(s.final_posture_error_deg < 0.01);
  // Force: lambda_ref = 0.1 is weighed against the torque cost and the terminal posture cost, which leave
  // ~2e-4 N of the reference; 1 % (1e-3 N) is the README's bound.
  CHECK(std::abs(s.final_lambda - 0.1) < 1e-3);
  // The fingertip presses (lambda > 0, docs/reference_problem.md's sign) from touchdown to the end, never pulls.
  CHECK(s.pulling_samples == 0);
  const auto lam = column(r, "lambda_N"), phase = column(r, "phase"), phi = column(r, "phi_m"), t = column(r, "t_s");
  const auto ctl = column(r, "controller");
  double max_abs_phi = 0;
  for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
    if (r.series(i, phase) != 1) continue;
    CHECK(r.series(i, lam) > 0);
    max_abs_phi = std::max(max_abs_phi, std::abs(r.series(i, phi)));
  }
  // Phi held at zero in contact: Baumgarte drift control against RK4 round-off; 1e-9 m is the simulator's
  // event tolerance scale (SimSettings) and far below the 0.09 mm that separates 37 from 36.87 deg.
  CHECK(max_abs_phi < 1e-9);
  // The switch precedes the contact (Fig. 3: the torque changes before the fingertip touches), and the
  // planned swing does not touch the surface before the switch.
  CHECK(s.contact_time > r.config.t_switch);
  CHECK(s.plan_max_phi < 0);
  for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
    if (r.series(i, t) < r.config.t_switch - 1e-12) CHECK(r.series(i, ctl) == 0);
    if (r.series(i, t) > r.config.t_switch + 1e-12) CHECK(r.series(i, ctl) == 1);
  }
  CHECK(s.torque_jump_at_switch > 0);
  CHECK(std::isfinite(s.impact_impulse));
  CHECK(s.impact_impulse > 0);
}

// The paper task's clearance is the constraint (free_phase.clearance_method: augmented_lagrangian, the default): the
// plan keeps the margin to free_phase.clearance_tolerance, in fewer iterations than the penalty, whose plan passes
// the margin by ~0.6 um; both taps succeed.
TEST_CASE("PaperTaskKeepsTheMarginWithTheLagrangian") {
  const TaskResult& r = paper_result();
  const TaskSummary& s = r.summary;
  REQUIRE(r.config.free_clearance_method == ClearanceMethod::AugmentedLagrangian);
  MESSAGE("augmented Lagrangian: " << s.ilqr_iterations << " iterations, " << s.clearance_inner_solves
                                   << " solves, max (Phi + margin) " << s.plan_max_clearance_violation << " m");
  CHECK(s.ilqr_converged());
  CHECK(s.plan_max_clearance_violation <= r.config.free_clearance_tolerance);  // the outer loop's stopping test
  CHECK(s.clearance_updates >= 1);
  CHECK(s.clearance_inner_solves == s.clearance_updates + 1);
  // One trace row per inner iteration and one per solve's final (stopping) backward pass.
  CHECK(r.ilqr_trace.rows() >= s.ilqr_iterations + s.clearance_inner_solves);
  // The cost history is the last inner solve's: robust mode's, never increasing (exact: the line search's test).
  for (std::size_t i = 1; i < r.ilqr_cost_history.size(); ++i) CHECK(r.ilqr_cost_history[i] <= r.ilqr_cost_history[i - 1]);
  TaskConfig c = TaskConfig::paper();
  c.free_clearance_method = ClearanceMethod::Penalty;
  const TaskResult p = run_task(c);
  MESSAGE("penalty: " << p.summary.ilqr_iterations << " iterations");
  REQUIRE(p.ok());
  CHECK(std::isnan(p.summary.plan_max_clearance_violation));  // not reported: the summary as before
  CHECK(s.ilqr_iterations < p.summary.ilqr_iterations);
  CHECK(p.summary.outcome.succeeded());
  CHECK(s.outcome.succeeded());
}

TEST_CASE("EverySeriesColumnHoldsWhatItsNameSays") {
  // One table names the columns and fills them (cpp/src/task/series_table.hpp); this recomputes each derived
  // column from the state columns of the same row, so a column filled from the wrong field fails here.
  const TaskResult& r = paper_result();
  const std::vector<std::string> expected = {
      "t_s",        "step",       "phase",           "controller",      "theta1_rad",
      "theta2_rad", "theta3_rad", "thetadot1_rad_s", "thetadot2_rad_s", "thetadot3_rad_s",
      "tau1_Nm",    "tau2_Nm",    "tau3_Nm",         "lambda_N",        "tip_x_m",
      "tip_y_m",    "phi_m",      "phidot_m_s",      "force_x_N",       "force_y_N",
      "pulling"};
  REQUIRE(r.columns == expected);
  REQUIRE(r.series.cols() == static_cast<Eigen::Index>(expected.size()));
  const Chain<3> chain(r.config.chain);
  const auto surface = Constraint<1>::line(r.config.surface_normal, r.config.surface_offset);
  const Vec2 normal = surface.jacobian().row(0).transpose();
  for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
    const auto row = r.series.row(i);
    const Vec<3> theta = row.segment<3>(column(r, "theta1_rad")).transpose();
    const Vec<3> thetadot = row.segment<3>(column(r, "thetadot1_rad_s")).transpose();
    const Vec2 tip = chain.fingertip(theta);
    const Scalar lambda = row(column(r, "lambda_N"));
    // The simulator computes these with the same functions from the same doubles: only the compiler's order of
    // operations may differ, a few ulps of the 0.1 m, 0.1 m/s and 0.1 N scales, so 1e-14 is far above round-off
    // and far below any mix-up of two columns (different quantities differ by > 1e-6 here).
    CHECK(std::abs(row(column(r, "tip_x_m")) - tip.x()) < 1e-14);
    CHECK(std::abs(row(column(r, "tip_y_m")) - tip.y()) < 1e-14);
    CHECK(std::abs(row(column(r, "phi_m")) - surface.value(tip)[0]) < 1e-14);
    CHECK(std::abs(row(column(r, "phidot_m_s")) - normal.dot(chain.jacobian(theta) * thetadot)) < 1e-14);
    CHECK(std::abs(row(column(r, "force_x_N")) - normal.x() * lambda) < 1e-14);  // eq. 5
    CHECK(std::abs(row(column(r, "force_y_N")) - normal.y() * lambda) < 1e-14);
    const bool in_contact = row(column(r, "phase")) == static_cast<int>(Phase::Contact);
    CHECK(row(column(r, "pulling")) == (in_contact && lambda < 0 ? 1 : 0));
    if (!in_contact) CHECK(lambda == 0);  // free motion: eq. 1, no multiplier
    // Step k covers [k dt, (k+1) dt] (sample.hpp); 1e-9 steps absorb the round-off of t = k dt.
    const Scalar k = row(column(r, "step")), t_steps = row(column(r, "t_s")) / r.config.dt;
    CHECK(k <= t_steps + 1e-9);
    CHECK(t_steps <= k + 1 + 1e-9);
  }
}

TEST_CASE("PrintedCostLetsTheForceDecay") {
  // docs/reference_problem.md: with eq. 54 as printed nothing holds lambda at 0.1; the regulator removes the force.
  const TaskResult r = run_task(TaskConfig::paper_as_printed());
  // The solvers do their part, but the tap does not hold the force: not a success (TaskOutcome).
  REQUIRE(r.summary.ilqr_converged());
  REQUIRE(r.summary.sim_status == SimStatus::Ok);
  CHECK(!r.ok());
  CHECK(r.summary.outcome.touched_down);
  CHECK(!r.summary.outcome.force_held);
  CHECK(r.summary.outcome.posture_held);
  CHECK(r.summary.outcome.never_pulled);
  MESSAGE("printed cost: final lambda " << r.summary.final_lambda << " N, peak " << r.summary.peak_lambda << " N");
  CHECK(r.summary.final_lambda < 0.02);             // far from 0.1 (it decays to ~4e-4 N)
  CHECK(r.summary.final_posture_error_deg < 0.01);  // the posture is still regulated
}

TEST_CASE("SameConfigGivesTheSameSeriesBitForBit") {
  const TaskResult b = run_task(TaskConfig::paper());
  const TaskResult& a = paper_result();
  REQUIRE(a.series.rows() == b.series.rows());
  CHECK((a.series.array() == b.series.array()).all());
}

TEST_CASE("BadConfigIsInvalidArgumentNamingTheKey") {
  TaskConfig c = TaskConfig::paper();
  c.t_switch = 0.7;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("timing.t_switch"), InvalidArgument);
  c = TaskConfig::paper();
  c.free_clearance.ramp = 0;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("free_phase.clearance_ramp"), InvalidArgument);
  c = TaskConfig::paper();
  c.free_clearance_tolerance = -1e-9;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("free_phase.clearance_tolerance"), InvalidArgument);
  c = TaskConfig::paper();
  c.theta_start = (VecX(3) << 60, 30, 30).finished() * deg;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("through the surface"), InvalidArgument);
  // Work the engine cannot do is refused before it starts, naming the key (1e7 steps needed ~17 GB and
  // ended in std::bad_alloc; 1e8 iterations reserved their trace up front).
  c = TaskConfig::paper();
  c.t_final = 1e4;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("timing.t_final / timing.dt"), InvalidArgument);
  c = TaskConfig::paper();
  c.free_max_iterations = 100000000;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("free_phase.max_iterations"), InvalidArgument);
  c.free_max_iterations = 2147483647;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("free_phase.max_iterations"), InvalidArgument);
  c = TaskConfig::paper();
  c.success_lambda_tolerance = 0;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("success.lambda_tolerance"), InvalidArgument);
  c = TaskConfig::paper();
  c.success_posture_tolerance = std::nan("");
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("success.posture_tolerance_deg"), InvalidArgument);
}

TEST_CASE("TheVerdictIsTheTapNotTheSolversStatuses") {
  // Each criterion of TaskOutcome fails on its own while the solvers report success.
  SUBCASE("the paper's tap succeeds with the default tolerances") {
    const TaskOutcome& o = paper_result().summary.outcome;
    CHECK(o.touched_down);
    CHECK(o.force_held);
    CHECK(o.posture_held);
    CHECK(o.never_pulled);
    CHECK(o.failure().empty());
  }
  SUBCASE("no contact: the surface out of reach") {
    TaskConfig c = TaskConfig::paper();
    c.surface_shift = 0.5;  // the real surface 50 cm beyond the modelled one: beyond the 17 cm finger
    const TaskResult r = run_task(c);
    CHECK(r.summary.sim_status == SimStatus::Ok);
    CHECK(!r.summary.outcome.touched_down);
    CHECK(!r.ok());
    CHECK(r.summary.outcome.failure().find("no contact") != std::string::npos);
  }
  SUBCASE("pulling: a finger ten times shorter, with the paper's weights") {
    // Its regulator diverges after touchdown: the fingertip pulls (~ -2.6 N at the end) and the
    // posture is far off, while the iLQR converges and the simulation reports ok.
    TaskConfig c = TaskConfig::paper();
    c.chain.lengths *= 0.1;
    c.chain.com_offsets *= 0.1;
    const TaskResult r = run_task(c);
    CHECK(r.summary.ilqr_converged());
    CHECK(r.summary.sim_status == SimStatus::Ok);
    CHECK(r.summary.pulling_samples > 0);
    CHECK(r.summary.outcome.touched_down);
    CHECK(!r.summary.outcome.never_pulled);
    CHECK(!r.summary.outcome.posture_held);
    CHECK(!r.ok());
  }
  SUBCASE("the tolerances come from the config") {
    // The paper's tap ends ~2e-4 N off the force reference and ~1e-3 deg off theta0 (the first test):
    // tolerances a decade below those must fail it, each on its own criterion.
    TaskConfig c = TaskConfig::paper();
    c.success_lambda_tolerance = 1e-5;
    const TaskResult r1 = run_task(c);
    CHECK(!r1.summary.outcome.force_held);
    CHECK(r1.summary.outcome.posture_held);
    c = TaskConfig::paper();
    c.success_posture_tolerance = 1e-4 * deg;
    const TaskResult r2 = run_task(c);
    CHECK(r2.summary.outcome.force_held);
    CHECK(!r2.summary.outcome.posture_held);
    CHECK(!r2.ok());
  }
}

TEST_CASE("ValidLookingConfigsTheEngineCannotServeAreRefusedByKey") {
  // Configs that passed the loader and then failed inside the engine with an internal message
  // ("solve_riccati: ... not positive definite at k = 249") and exit 1: each now either runs or is an
  // InvalidArgument that names the keys it comes from.
  std::vector<std::pair<std::string, TaskConfig>> cases;
  TaskConfig c = TaskConfig::paper();
  c.chain = ChainParams::uniform(1);
  c.theta_start = VecX::Constant(1, 100 * deg);
  c.thetadot_start = VecX::Zero(1);
  c.theta0 = VecX::Constant(1, 90 * deg);
  c.project_theta0 = true;
  cases.push_back({"model: the contact task needs at least 2 links", c});
  c = TaskConfig::paper();
  c.chain.com_offsets.setZero();
  cases.push_back({"model: the inertia matrix is singular", c});
  c = TaskConfig::paper();
  c.contact_qf = 1e300;
  cases.push_back({"contact_phase.qf must be 0 or lie in [1e-12, 1e12]", c});
  c = TaskConfig::paper();
  c.contact_r2 = 1e-300;
  cases.push_back({"contact_phase.r2 must be 0 or lie in [1e-12, 1e12]", c});
  c = TaskConfig::paper();
  c.theta0.setZero();  // the finger straight along the normal: the constraint is singular there
  c.project_theta0 = true;
  cases.push_back({"contact_phase.theta0_deg", c});
  c = TaskConfig::paper();
  c.chain.masses *= 1e-6;
  cases.push_back({"model.", c});
  c = TaskConfig::paper();
  c.chain.lengths *= 1e-3;
  c.chain.com_offsets *= 1e-3;
  cases.push_back({"model.", c});
  for (const auto& kase : cases) {
    // Named references, not a structured binding: INFO captures `expected` in a lambda, which C++17 does not allow
    // for a structured binding (clang refuses it; the sanitizer build uses clang).
    const std::string& expected = kase.first;
    const TaskConfig& config = kase.second;
    INFO("expected: " << expected);
    try {
      const TaskResult r = run_task(config);
      // Only the scaled fingers (the "model." cases) may run instead of being refused.
      CHECK(expected == "model.");
      MESSAGE("ran: ok = " << r.ok() << ", " << r.summary.outcome.failure());
    } catch (const InvalidArgument& e) {
      CHECK(std::string(e.what()).find(expected) != std::string::npos);
      CHECK(std::string(e.what()).rfind("task: ", 0) == 0);
    }
  }
}

TEST_CASE("ACommandDelayHoldsTheStartTorqueThenAppliesEachCommandDLate") {
  // actuator.delay = 20 ms on the paper's task: the designs are the same as without it (the delay acts in
  // the simulation only), so the first command, the iLQR's at step 0 from the start state, is the undelayed
  // run's first torque, and it now acts at step d. Before that the joints hold the start posture's gravity
  // torque: zero in the paper's horizontal plane, so the finger stays exactly at rest (RK4 of a zero
  // acceleration). Exact comparisons: the same numbers through the same arithmetic.
  TaskConfig c = TaskConfig::paper();
  c.actuator_delay = 0.02;
  const int d = c.actuator_delay_steps();
  REQUIRE(d == 20);
  const TaskResult r = run_task(c);
  const TaskResult& p = paper_result();
  const auto tau1 = column(r, "tau1_Nm"), theta1 = column(r, "theta1_rad");
  for (int k = 0; k < d; ++k) {
    CHECK(r.series.row(k).segment<3>(tau1).isZero(0));
    CHECK(r.series.row(k).segment<3>(theta1) == p.series.row(0).segment<3>(theta1));
  }
  CHECK(r.series.row(d).segment<3>(theta1) == p.series.row(0).segment<3>(theta1));
  CHECK(r.series.row(d).segment<3>(tau1) == p.series.row(0).segment<3>(tau1));
  CHECK(r.series.row(d + 1).segment<3>(tau1) != p.series.row(1).segment<3>(tau1));  // from a state still at rest
  // Which controller's command acts: the contact law's from t_switch + d on.
  const auto ctl = column(r, "controller"), t = column(r, "t_s");
  for (Eigen::Index i = 0; i + 1 < r.series.rows(); ++i)
    CHECK(r.series(i, ctl) == (r.series(i, t) >= c.t_switch + c.actuator_delay - 1e-12 ? 1 : 0));
  MESSAGE("paper task with a 20 ms command delay: touchdown " << r.summary.contact_time << " s, final lambda "
                                                              << r.summary.final_lambda << " N, posture "
                                                              << r.summary.final_posture_error_deg << " deg, pulling "
                                                              << r.summary.pulling_samples << ", succeeded "
                                                              << r.summary.outcome.succeeded());
  // A delay off the control grid or negative names its key.
  c.actuator_delay = 0.0205;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("actuator.delay must be a whole number of timing.dt"),
                       InvalidArgument);
  c.actuator_delay = -0.001;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("actuator.delay must lie in [0, t_final]"), InvalidArgument);
}

namespace {
//! The paper's task with a 40 ms torque lag on every joint (issue 18): apps/paper.yaml with actuator.time_constant.
const TaskResult& lagged_result() {
  static const TaskResult r = [] {
    TaskConfig c = TaskConfig::paper();
    c.actuator_time_constant = 0.04;
    return run_task(c);
  }();
  return r;
}
}  // namespace

TEST_CASE("TheDesignReportsItsRelativeDegrees") {
  // Definitions 1-2 on the paper's finger: sigma = r = 2 (section III.B); with the lag the command reaches the
  // constraint one step later, r = 3 (docs/actuator_lag.md). Whole numbers: exact.
  CHECK(paper_result().summary.relative_degree_sigma == std::vector<int>{2});
  CHECK(paper_result().summary.relative_degree_r == std::vector<int>{2});
  CHECK(lagged_result().summary.relative_degree_sigma == std::vector<int>{2});
  CHECK(lagged_result().summary.relative_degree_r == std::vector<int>{3});
  CHECK(lagged_result().summary.reduced_dim == 7);  // 3n - 2m
}

TEST_CASE("TheLaggedJointsFollowTheCommandThroughTheExactLag") {
  // The series' torque is the actuator's state, its u columns the command: on every grid step
  // tau_{k+1} = tau_k + (1 - exp(-dt/T)) (u_k - tau_k) (sim/lagged_policy.hpp), the same arithmetic up to the
  // rounding of one multiply-add: 1e-12 of the torque scale.
  const TaskResult& r = lagged_result();
  const Scalar T = r.config.actuator_time_constant, dt = r.config.dt, g = -std::expm1(-dt / T);
  const auto tau1 = column(r, "tau1_Nm"), u1 = column(r, "u1_Nm"), step = column(r, "step");
  REQUIRE(r.columns.size() == paper_result().columns.size() + 3);  // u1..u3 after the paper's columns
  const Scalar scale = r.series.middleCols(tau1, 3).cwiseAbs().maxCoeff();
  REQUIRE(scale > 0);
  int checked = 0;
  for (Eigen::Index i = 0; i + 1 < r.series.rows(); ++i) {
    if (r.series(i + 1, step) != r.series(i, step) + 1) continue;  // an event row in between: not one period apart
    // The sample at t_final records the torque held over the last period (no controller call follows it).
    if (r.series(i + 1, step) >= r.config.steps_total()) continue;
    for (int j = 0; j < 3; ++j) {
      const Scalar tau = r.series(i, tau1 + j), u = r.series(i, u1 + j);
      CHECK(std::abs(r.series(i + 1, tau1 + j) - (tau + g * (u - tau))) <= 1e-12 * scale);
    }
    ++checked;
  }
  CHECK(checked > r.config.steps_total() / 2);
  // The joints start at the torque held at rest (none in the paper's horizontal plane).
  CHECK(r.series.row(0).segment<3>(tau1).isZero(0));
}

TEST_CASE("ThePaperTaskWithAFortyMillisecondLag") {
  const TaskResult& r = lagged_result();
  const TaskSummary& s = r.summary;
  MESSAGE("T = 40 ms: ilqr " << std::string(to_string(s.ilqr_status)) << " in " << s.ilqr_iterations << " (cost " << s.ilqr_cost
                             << "), touchdown " << s.contact_time << " s, impulse " << s.impact_impulse
                             << " N s, peak " << s.peak_lambda << " N, final lambda " << s.final_lambda
                             << " N, posture " << s.final_posture_error_deg << " deg, pulling " << s.pulling_samples
                             << ", loop rho " << s.loop_spectral_radius << ", " << s.outcome.failure());
  // It plans, touches down and presses without pulling on the lagged finger; the paper task's bounds are
  // ThePaperTaskWithAFortyMillisecondLagCompletes below.
  CHECK(s.ilqr_converged());
  CHECK(s.sim_status == SimStatus::Ok);
  CHECK(s.loop_stable());
  CHECK(s.outcome.touched_down);
  CHECK(s.outcome.never_pulled);
}

TEST_CASE("ThePaperTaskWithAFortyMillisecondLagCompletes") {
  // Issue 18's must-show: with T = 40 ms the paper's task meets the bounds PaperTaskReachesThePostureAndTheForce
  // holds the T = 0 task to. It needs the lagged design's terminal terms (LaggedTerminalWeights::at_rest(),
  // docs/actuator_lag.md "Rest at t_final"); without them it ends at 0.126 N and 0.012 deg.
  const TaskResult& r = lagged_result();
  const TaskSummary& s = r.summary;
  INFO("final lambda " << s.final_lambda << " N, posture error " << s.final_posture_error_deg << " deg, pulling "
                       << s.pulling_samples);
  CHECK(r.ok());
  // Force: the bound, 1e-3 N (1 %) of lambda_ref = 0.1 N, the README's for T = 0. Measured 6e-5 N off: the
  // last period's force weight holds it, and what is left is the design's linear model against the RK4 plant and
  // the lag's Euler gain dt/T against its exact sample (3e-4 relative), both well inside 1e-3.
  CHECK(std::abs(s.final_lambda - 0.1) < 1e-3);
  // Posture: the bound, 0.01 deg, as for T = 0. Measured 0.0019 deg (T = 0: 0.0012 deg): the terminal cost
  // Qf = I against the command cost leaves ~2e-3 deg at 600 ms; 0.01 deg is 5x that.
  CHECK(s.final_posture_error_deg < 0.01);
  // No pulling: the fingertip presses (lambda > 0) on every contact sample from touchdown to t_final. A sign:
  // exact. The lowest force is 0.099 N.
  CHECK(s.pulling_samples == 0);
  const auto lam = column(r, "lambda_N"), phase = column(r, "phase");
  int contact = 0;
  for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
    if (r.series(i, phase) != 1) continue;
    ++contact;
    CHECK(r.series(i, lam) > 0);
  }
  CHECK(contact > 100);  // touchdown at 387 ms: ~210 contact samples
}

TEST_CASE("BadActuatorTimeConstantsNameTheKey") {
  TaskConfig c = TaskConfig::paper();
  for (Scalar T : {-0.01, std::nan("")}) {
    c.actuator_time_constant = T;
    CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("actuator.time_constant must be finite and >= 0"),
                         InvalidArgument);
  }
  c.actuator_time_constant = 0.0005;  // dt = 1 ms = 2T: the designs' Euler step of the lag would not decay
  try {
    run_task(c);
    FAIL("dt >= 2T ran");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).find("actuator.time_constant must be 0 (no lag) or > timing.dt / 2") !=
          std::string::npos);
    CHECK(e.field() == "actuator.time_constant");
  }
  c.actuator_time_constant = 0.02;
  c.friction = 0.5;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("actuator.time_constant > 0 is for the frictionless line"),
                       InvalidArgument);
  c.friction = 0;
  c.contact_switch = ContactSwitch::TouchdownOrTime;
  CHECK_THROWS_WITH_AS(run_task(c), doctest::Contains("actuator.time_constant > 0 needs contact_phase.switch: time"),
                       InvalidArgument);
}
