// run_task: validation, then the fixed-size engine for the paper's 3-link finger, else run-time size.
#include "finger_lq/task.hpp"

#include "run_task_fixed.hpp"

namespace finger_lq {

TaskResult run_task(const TaskConfig& config, const TaskProgress& progress) {
  config.validate();
  if (config.dof() == 3) return detail::run_task_fixed<3>(config, progress);
  return detail::run_task_fixed<Dynamic>(config, progress);
}

}  // namespace finger_lq
