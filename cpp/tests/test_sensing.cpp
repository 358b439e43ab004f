// Contact sensing and the soft landing (issue 15, items 2 and 3): the switch at a sensed touchdown, the fixed
// switch unchanged, a surface nearer than modelled held without pulling, and the free phase's landing-speed term
// against central differences.
#include <cmath>
#include <random>
#include <string>

#include "finger_lq/control/landing_speed.hpp"
#include "finger_lq/task.hpp"
#include "support/series_column.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {
const double deg = M_PI / 180.0;

//! The first series row in contact (phase 1), and the first row the contact law drives (controller 1).
Eigen::Index first_row(const TaskResult& r, const std::string& name) {
  const auto c = column(r, name);
  for (Eigen::Index i = 0; i < r.series.rows(); ++i)
    if (r.series(i, c) == 1) return i;
  return -1;
}

TaskConfig shifted(double shift_m, ContactSwitch sw) {
  TaskConfig c = TaskConfig::paper();
  c.surface_shift = shift_m;
  c.contact_switch = sw;
  return c;
}
}  // namespace

TEST_CASE("ATouchdownBeforeTheSwitchTimeSwitchesAtTheTouchdown") {
  // A surface 2 mm nearer than modelled: the iLQR law touches it before t_switch (the study's median 303 ms).
  const TaskResult fixed = run_task(shifted(-2e-3, ContactSwitch::Time));
  const TaskResult sensed = run_task(shifted(-2e-3, ContactSwitch::TouchdownOrTime));
  const double t_switch = fixed.config.t_switch;
  const auto t = column(fixed, "t_s"), ctl = column(fixed, "controller");
  REQUIRE(fixed.summary.contact_time < t_switch);
  // Fixed switch: the iLQR law drives until t_switch, touchdown or not.
  for (Eigen::Index i = 0; i < fixed.series.rows(); ++i)
    if (fixed.series(i, t) < t_switch - 1e-12) CHECK(fixed.series(i, ctl) == 0);
  // Sensing: the same run up to the touchdown (bit for bit), then the contact law from the first control
  // instant after it, one control period (1 ms) at most after the touchdown.
  CHECK(sensed.summary.contact_time == fixed.summary.contact_time);
  const Eigen::Index i_switch = first_row(sensed, "controller");
  REQUIRE(i_switch > 0);
  const double t_sw = sensed.series(i_switch, t);
  CHECK(t_sw >= sensed.summary.contact_time);
  CHECK(t_sw <= sensed.summary.contact_time + sensed.config.dt + 1e-12);
  CHECK(t_sw < t_switch);
  for (Eigen::Index i = 0; i < i_switch; ++i) CHECK(sensed.series.row(i) == fixed.series.row(i));
  for (Eigen::Index i = i_switch; i < sensed.series.rows(); ++i) CHECK(sensed.series(i, ctl) == 1);
}

TEST_CASE("SensingHoldsTheForceOnANearerSurfaceWithoutPulling") {
  const TaskResult fixed = run_task(shifted(-2e-3, ContactSwitch::Time));
  const TaskResult sensed = run_task(shifted(-2e-3, ContactSwitch::TouchdownOrTime));
  INFO("fixed: peak " << fixed.summary.peak_lambda << " N, final " << fixed.summary.final_lambda << " N; sensed: peak "
                      << sensed.summary.peak_lambda << " N, final " << sensed.summary.final_lambda << " N");
  // The task's own success tolerance (0.01 N, the study's criterion) on the force at t_final, and no sample
  // in contact with lambda < 0.
  CHECK(std::abs(sensed.summary.final_lambda - 0.1) <= sensed.config.success_lambda_tolerance);
  CHECK(sensed.summary.pulling_samples == 0);
  // The bound for a 1-3 mm nearer surface: a peak force of at most 0.15 N (1.5x the target), where the
  // fixed switch presses on with the iLQR law (the study's median 0.67 N).
  CHECK(sensed.summary.peak_lambda <= 0.15);
  CHECK(fixed.summary.peak_lambda > sensed.summary.peak_lambda);
}

TEST_CASE("TheFixedSwitchIsUnchangedWhenTheTouchdownComesAfterIt") {
  // The modelled surface: the touchdown (364 ms) comes after t_switch (350 ms), so sensing switches at t_switch
  // too; without an approach speed the law is the planned one until the touchdown, bit for bit.
  const TaskResult fixed = run_task(shifted(0, ContactSwitch::Time));
  const TaskResult sensed = run_task(shifted(0, ContactSwitch::TouchdownOrTime));
  REQUIRE(fixed.summary.contact_time > fixed.config.t_switch);
  const auto t = column(fixed, "t_s");
  const Eigen::Index i_switch = first_row(sensed, "controller");
  // The switch step's time k dt against t_switch: equal up to the rounding of 350 x 0.001.
  CHECK(sensed.series(i_switch, t) == doctest::Approx(fixed.config.t_switch).epsilon(1e-12));
  CHECK(sensed.summary.contact_time == fixed.summary.contact_time);
  for (Eigen::Index i = 0; i < fixed.series.rows() && fixed.series(i, t) <= fixed.summary.contact_time; ++i)
    CHECK(sensed.series.row(i) == fixed.series.row(i));
  // After it, the law moved to the touchdown's equilibrium holds the force as the planned one does (same tolerance).
  CHECK(std::abs(sensed.summary.final_lambda - 0.1) <= sensed.config.success_lambda_tolerance);
  CHECK(sensed.summary.pulling_samples == 0);
}

TEST_CASE("TheApproachSpeedServoLandsAFartherSurfaceSlowly") {
  // A surface 2 mm farther than modelled: the fixed switch's u0 accelerates the fingertip over the gap; the
  // servo holds its normal speed near contact_phase.approach_speed instead.
  TaskConfig c = shifted(2e-3, ContactSwitch::TouchdownOrTime);
  c.approach_speed = 0.02;
  const TaskResult fixed = run_task(shifted(2e-3, ContactSwitch::Time));
  const TaskResult servo = run_task(c);
  INFO("fixed: " << fixed.summary.approach_velocity << " m/s, servo: " << servo.summary.approach_velocity << " m/s");
  // First-order decay to 0.02 m/s at 50/s from the speed at the switch: within 10 % of it after the ~100 ms the
  // 2 mm take at that speed.
  CHECK(servo.summary.approach_velocity == doctest::Approx(0.02).epsilon(0.1));
  CHECK(servo.summary.impact_impulse < fixed.summary.impact_impulse);
  CHECK(std::abs(servo.summary.final_lambda - 0.1) <= servo.config.success_lambda_tolerance);
  CHECK(servo.summary.pulling_samples == 0);
}

TEST_CASE("SensingKeysAreValidated") {
  TaskConfig c = TaskConfig::paper();
  c.approach_speed = -1;
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("contact_phase.approach_speed"), InvalidArgument);
  c.approach_speed = 0.02;  // needs contact sensing: without it nothing ends the servo
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("contact_phase.switch"), InvalidArgument);
  c.contact_switch = ContactSwitch::TouchdownOrTime;
  CHECK_NOTHROW(c.validate());
  c.free_landing.weight = -1;
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("free_phase.landing_weight"), InvalidArgument);
  c.free_landing.weight = 1;
  c.free_landing.band = 0;
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("free_phase.landing_band"), InvalidArgument);
}

TEST_CASE("LandingSpeedGradientAndHessianMatchCentralDifferences") {
  const Chain<3> chain(ChainParams::paper());
  // A tilted surface line, so that both components of the normal enter.
  const Constraint<1> surface = Constraint<1>::line(Vec2(1, 0.3), 0.01);
  const LandingSpeedSettings settings{2.0, 2e-3};
  const LandingSpeed<3, 1> term(chain, surface, settings);
  // The test's own pieces, from the formula in landing_speed.hpp: Phi from the fingertip, Phidot as the
  // central difference of Phi along the motion, the gate by its definition.
  const auto phi = [&](const Vec<3>& th) { return surface.value(chain.fingertip(th))[0]; };
  const auto phidot = [&](const Vec<6>& x) {
    const double h = 1e-5;
    return (phi(x.head<3>() + h * x.tail<3>()) - phi(x.head<3>() - h * x.tail<3>())) / (2 * h);
  };
  const auto value = [&](const Vec<6>& x) {
    const double s = std::max(0.0, phidot(x));
    const double sigma = std::clamp((phi(x.head<3>()) + 2 * 2e-3) / 2e-3, 0.0, 1.0);
    return 0.5 * 2.0 * sigma * s * s;
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int on_ramp = 0, inside = 0;
  for (int trial = 0; trial < 20000 && (on_ramp < 5 || inside < 5); ++trial) {
    Vec<6> x;
    x << 60 * deg + 20 * deg * u(rng), 30 * deg + 20 * deg * u(rng), 37 * deg + 20 * deg * u(rng), u(rng), u(rng),
        u(rng);
    const double p = phi(x.head<3>());
    const bool ramp = p > -4e-3 + 1e-4 && p < -2e-3 - 1e-4;  // away from the gate's kinks
    const bool in = p > -2e-3 + 1e-4;
    if (!(ramp || in) || term.normal_speed(x) < 1e-3) continue;
    (ramp ? on_ramp : inside)++;
    // The value against the test's own formula: Phidot's central difference (h = 1e-5) is off by
    // O(h^2 |d^3 Phi|) + round-off ~ 1e-12 m/s against speeds of ~0.01-0.3 m/s.
    CHECK(term.value(x, 0) == doctest::Approx(value(x)).epsilon(1e-8));
    Vec<6> g = Vec<6>::Zero();
    Mat<6, 6> H = Mat<6, 6>::Zero();
    term.accumulate(x, 0, 1.0, g, H);
    Vec<6> g_fd, dphidot;
    for (int i = 0; i < 6; ++i) {
      const double h = 1e-6;
      Vec<6> xp = x, xm = x;
      xp[i] += h;
      xm[i] -= h;
      g_fd[i] = (value(xp) - value(xm)) / (2 * h);
      dphidot[i] = (phidot(xp) - phidot(xm)) / (2 * h);
    }
    // Central differences (h = 1e-6) of a smooth function away from the kinks: the inner difference's ~1e-12
    // error over h leaves ~1e-6 on each entry; the bound, 1e-4 relative plus 1e-5 absolute, is 10x that.
    for (int i = 0; i < 6; ++i) CHECK(g[i] == doctest::Approx(g_fd[i]).epsilon(1e-4).scale(1e-1));
    // Gauss-Newton Hessian w sigma g g^T with g = dPhidot/dx, against Phidot's own central differences.
    const double sigma = std::clamp((phi(x.head<3>()) + 4e-3) / 2e-3, 0.0, 1.0);
    const Mat<6, 6> H_gn = 2.0 * sigma * dphidot * dphidot.transpose();
    CHECK((H - H_gn).norm() <= 1e-4 * (1 + H_gn.norm()));
    CHECK(H == H.transpose());
  }
  CHECK(on_ramp >= 5);
  CHECK(inside >= 5);
  // Moving away (Phidot <= 0) or far from the surface: nothing.
  Vec<6> x;
  x << 78.41 * deg, 28.04 * deg, 28.09 * deg, 0, 0, 0;
  CHECK(term.value(x, 0) == 0);
}
