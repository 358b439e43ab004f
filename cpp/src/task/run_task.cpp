// run_task: validation, then the fixed-size engine for the paper's 3-link finger, else run-time size.
#include "finger_lq/task.hpp"

#include <cmath>

#include "run_task_fixed.hpp"

namespace finger_lq {

namespace {
//! The verdict on the tap from the summary's figures and the config's success tolerances.
TaskOutcome judge(const TaskConfig& c, const TaskSummary& s) {
  TaskOutcome o;
  o.touched_down =
      std::isfinite(s.contact_time) && std::isfinite(s.final_lambda);  // final_lambda: in contact at the end
  o.force_held =
      std::isfinite(s.final_lambda) && std::abs(s.final_lambda - c.lambda_target()) <= c.success_lambda_tolerance;
  // With friction the force is a vector: all of it within the tolerance of the reference vector.
  if (c.friction > 0)
    o.force_held = s.final_force.allFinite() && (s.final_force - c.force_target()).norm() <= c.success_lambda_tolerance;
  o.posture_held =
      std::isfinite(s.final_posture_error_deg) && s.final_posture_error_deg <= c.success_posture_tolerance * 180 / M_PI;
  o.never_pulled = s.pulling_samples == 0;
  return o;
}
}  // namespace

TaskResult run_task(const TaskConfig& config, const TaskProgress& progress) {
  config.validate();
  TaskResult r = config.dof() == 3 ? detail::run_task_fixed<3>(config, progress)
                                   : detail::run_task_fixed<Dynamic>(config, progress);
  r.summary.outcome = judge(r.config, r.summary);
  return r;
}

}  // namespace finger_lq
