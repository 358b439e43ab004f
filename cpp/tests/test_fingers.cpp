// Designs that work for any finger (issue 15, item 1): the finger-scaled weights give the paper's finger the
// paper's numbers bit for bit and carry them over to fingers of other sizes and proportions; with the exact ZOH
// design and the equilibrium torque reference (the shipped defaults, TaskConfig::defaults()) all of them complete
// the paper's task, with the paper's contact design (explicit Euler, eq. 54's weight on tau) only the 1x-2x do.
#include <cmath>
#include <cstdio>
#include <string>

#include "finger_lq/model/chain.hpp"
#include "finger_lq/task.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using namespace finger_lq::test;

namespace {

//! The paper's task, with the shipped defaults for every key but the finger, with the paper's finger scaled by s:
//! lengths x s, masses x s^3 (the volume), point masses at the distal ends as in the paper. The surface x = 0
//! still passes through the fingertip at theta0 (p_x scales).
TaskConfig scaled_finger(double s) {
  TaskConfig c = TaskConfig::defaults();
  c.chain.lengths *= s;
  c.chain.masses *= s * s * s;
  c.chain.com_offsets = c.chain.lengths;
  return c;
}

//! The paper's task with the anthropometric index finger of a 19 cm hand, as python/finger_lq/presets.py builds it
//! (anthropometric_index_finger(): Buchholz et al. 1992 segment ratios, solid cylinders of 2.0/1.8/1.6 cm at
//! 1.16 kg/l, centres of mass at mid-length; python/tests/test_presets.py checks the Python preset gives the
//! same run), with the surface moved through its fingertip at theta0; the shipped defaults for every other key.
TaskConfig anthropometric_finger() {
  TaskConfig c = TaskConfig::defaults();
  const VecX l = 0.19 * (VecX(3) << 0.245, 0.143, 0.097).finished();
  const VecX d = (VecX(3) << 0.020, 0.018, 0.016).finished();
  const VecX m = (1160.0 * M_PI / 4 * d.array().square() * l.array()).matrix();
  c.chain.lengths = l;
  c.chain.masses = m;
  c.chain.com_offsets = l / 2;
  c.chain.inertias = (m.array() * (3 * (d.array() / 2).square() + l.array().square()) / 12).matrix();
  c.surface_offset = Chain<3>(c.chain).fingertip(c.theta0).x();
  return c;
}

struct Row {
  std::string name;
  TaskConfig config;
};

}  // namespace

// For the paper's finger and timing every scale ratio is exactly 1, so the designs get eqs. 53-54's numbers bit
// for bit (==): the ratios are x / x_paper computed with the same arithmetic, and a weight times 1.0 is itself.
TEST_CASE("ThePapersFingerKeepsThePapersWeightsExactly") {
  for (const TaskConfig& c : {TaskConfig::paper(), TaskConfig::paper_as_printed()}) {
    const FingerScales f = c.finger_scales();
    CHECK(f.inertia_ratio == 1.0);
    CHECK(f.length_ratio == 1.0);
    CHECK(f.time_ratio == 1.0);
    const DesignWeights w = c.design_weights();
    CHECK(w.free_r == 1e-4);
    CHECK(w.free_qf_angle == 1.0);
    CHECK(w.free_qf_rate == 1.0);
    CHECK(w.contact_r1 == 1e-3);
    CHECK(w.contact_r2 == 1e-4);
    CHECK(w.contact_qf_angle == 1.0);
    CHECK(w.contact_qf_rate == 1.0);
  }
  // The scales themselves: the straight finger's inertia about the first joint, 0.05 (0.06^2 + 0.12^2) +
  // 0.03 0.17^2 kg m^2, and its length 0.17 m. Tolerance kRoundOff: a few flops.
  const FingerScales f = TaskConfig::paper().finger_scales();
  CHECK(std::abs(f.inertia - (0.05 * (0.0036 + 0.0144) + 0.03 * 0.0289)) <= kRoundOff * f.inertia);
  CHECK(std::abs(f.length - 0.17) <= kRoundOff * 0.17);
  CHECK(f.time == 0.5);
}

// A finger s times the paper's (masses s^3) has inertia s^5 and length s times the paper's: torque weights
// x s^-10, the force weight x s s^-5, angles and rates as given (same timing). With a shorter task (t_contact
// 0.25 s, rT = 1/2) the torque weights x rT^3, the force weight x rT and the rate part of qf x rT^2. Absolute
// weights are used as given.
// Tolerance kRoundOff relative: the ratios are products of a few rounded numbers.
TEST_CASE("ScaledWeightsFollowTheFingersInertiaLengthAndTimeScale") {
  const TaskConfig c = scaled_finger(0.5);
  const DesignWeights w = c.design_weights();
  const double s10 = std::pow(0.5, 10);
  CHECK(std::abs(w.free_r - 1e-4 / s10) <= kRoundOff * w.free_r);
  CHECK(std::abs(w.contact_r2 - 1e-4 / s10) <= kRoundOff * w.contact_r2);
  CHECK(std::abs(w.contact_r1 - 1e-3 * 0.5 / std::pow(0.5, 5)) <= kRoundOff * w.contact_r1);
  CHECK(w.free_qf_rate == 1.0);
  TaskConfig quick = TaskConfig::paper();
  quick.t_contact = 0.25;
  const DesignWeights q = quick.design_weights();
  CHECK(std::abs(q.free_r - 1e-4 / 8) <= kRoundOff * q.free_r);
  CHECK(std::abs(q.contact_r1 - 1e-3 / 2) <= kRoundOff * q.contact_r1);
  CHECK(std::abs(q.free_qf_rate - 0.25) <= kRoundOff);
  CHECK(q.free_qf_angle == 1.0);
  TaskConfig absolute = c;
  absolute.weight_scaling = WeightScaling::Absolute;
  CHECK(absolute.design_weights().free_r == 1e-4);
  CHECK(absolute.design_weights().contact_r1 == 1e-3);
}

namespace {

//! The paper's contact design (apps/paper.yaml): explicit Euler (eq. 20), eq. 54's torque weight on tau itself.
TaskConfig papers_contact_design(TaskConfig c) {
  c.contact_discretisation = Discretisation::ExplicitEuler;
  c.contact_torque_reference = TorqueReference::Zero;
  return c;
}

const Row* finger_rows() {
  static const Row rows[] = {{"0.5x", scaled_finger(0.5)},  {"0.75x", scaled_finger(0.75)},
                             {"1x", scaled_finger(1.0)},    {"1.5x", scaled_finger(1.5)},
                             {"2x", scaled_finger(2.0)},    {"anthropometric", anthropometric_finger()}};
  return rows;
}
constexpr int kFingerRows = 6;

//! Issue 15's must-show on one run: lambda within 1e-3 N of lambda_ref and every joint within 0.01 deg of theta0 at
//! t_final, never pulling (the thresholds test_task.cpp holds the paper's finger to), and the loop stable on the
//! exact linear model.
bool completes(const TaskResult& r) {
  const TaskSummary& s = r.summary;
  return std::abs(s.final_lambda - 0.1) < 1e-3 && s.final_posture_error_deg < 0.01 && s.pulling_samples == 0 &&
         s.loop_stable() && r.ok();
}

void print_row(const char* design, const std::string& name, const TaskResult& r) {
  const TaskSummary& s = r.summary;
  std::printf("%-22s %-15s iLQR %-15s %3d it, contact %.4f s, lambda %.6f N (peak %.4f), posture %.5f deg, "
              "pulling %d, loop rho %.6f (design model %.6f)\n",
              design, name.c_str(), to_string(s.ilqr_status), s.ilqr_iterations, s.contact_time, s.final_lambda,
              s.peak_lambda, s.final_posture_error_deg, s.pulling_samples, s.loop_spectral_radius,
              s.loop_design_model_spectral_radius);
}

}  // namespace

// The must-show of issue 15: with the shipped defaults (finger-scaled weights, design.discretisation: zoh,
// contact_phase.torque_reference: equilibrium), fingers 0.5x to 2x the paper's (masses with the volume) and the
// anthropometric finger complete the paper's task (README, "Other fingers").
TEST_CASE("FingersOfOtherSizesCompleteThePapersTaskWithTheShippedDefaults") {
  const TaskConfig d = TaskConfig::defaults();
  REQUIRE(d.weight_scaling == WeightScaling::FingerScaled);
  REQUIRE(d.contact_discretisation == Discretisation::ZeroOrderHold);
  REQUIRE(d.contact_torque_reference == TorqueReference::Equilibrium);
  for (int i = 0; i < kFingerRows; ++i) {
    const Row& row = finger_rows()[i];
    CAPTURE(row.name);
    const TaskResult r = run_task(row.config);
    print_row("defaults (zoh, u0)", row.name, r);
    CHECK(completes(r));
  }
}

// With the paper's contact design (explicit Euler, eq. 54 weighting tau itself; apps/paper.yaml's, which keeps the
// paper's task bit for bit) and the finger-scaled weights, the larger fingers complete the task and the smaller
// ones do not: eq. 54's regulator sheds the part of u0 that does not load the contact (its weight R sees torque,
// not its deviation from u0), and a light finger drifts off theta0 faster than the terminal weight brings it back.
// The loop check passes for all of them: the failure is not the linear loop's. Each failed tap is flagged.
TEST_CASE("WithThePapersContactDesignOnlyTheLargerFingersComplete") {
  for (int i = 0; i < kFingerRows; ++i) {
    const Row& row = finger_rows()[i];
    CAPTURE(row.name);
    const TaskResult r = run_task(papers_contact_design(row.config));
    print_row("paper's (euler, tau)", row.name, r);
    CHECK(r.summary.loop_stable());
    const bool larger = row.name == "1x" || row.name == "1.5x" || row.name == "2x";
    CHECK(completes(r) == larger);
    if (!completes(r)) CHECK(r.ok() == r.summary.outcome.succeeded());  // a failed tap is never ok
  }
}

// The stability check at design time: the 0.5x finger at dt = 0.1 s with the Euler design has a loop that is
// stable on its own model and unstable on the exact one (rho ~0.4 and ~1.4). design.stability_check: error
// refuses it in one line naming the radius; warn runs it and reports it; the ZOH design's loop is stable.
TEST_CASE("TheStabilityCheckRefusesOrReportsALoopUnstableOnTheExactModel") {
  TaskConfig c = papers_contact_design(scaled_finger(0.5));
  c.dt = 0.1;
  c.t_switch = 0.3;
  c.stability_check = StabilityCheck::Error;
  try {
    run_task(c);
    CHECK(false);
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    CHECK(m.find("closed loop is unstable on the linear model (spectral radius ") != std::string::npos);
    CHECK(m.find("design.stability_check: warn") != std::string::npos);
    CHECK(m.find('\n') == std::string::npos);
  }
  c.stability_check = StabilityCheck::Warn;
  const TaskResult warned = run_task(c);
  std::printf("0.5x at dt = 0.1 s, Euler: loop rho %.4f on the exact model, %.4f on its own\n",
              warned.summary.loop_spectral_radius, warned.summary.loop_design_model_spectral_radius);
  CHECK(!warned.summary.loop_stable());
  CHECK(warned.summary.loop_spectral_radius > 1);
  CHECK(warned.summary.loop_design_model_spectral_radius < 1);
  c.stability_check = StabilityCheck::Error;
  c.contact_discretisation = Discretisation::ZeroOrderHold;
  CHECK(run_task(c).summary.loop_stable());
}

// The verdict flags a failed tap: the anthropometric finger with the paper's absolute weights (the numbers tuned
// to the paper's finger) diverges in contact, and the summary says the force and the posture were not held.
TEST_CASE("AFailedTapIsNotReportedAsOk") {
  TaskConfig c = papers_contact_design(anthropometric_finger());
  c.weight_scaling = WeightScaling::Absolute;
  const TaskResult r = run_task(c);
  CHECK(!r.ok());
  CHECK(!r.summary.outcome.succeeded());
  CHECK(!r.summary.outcome.force_held);
}
