#pragma once
// run_task's stages with the actuator lag (actuator.time_constant > 0, issue 18): declared here, defined in
// lagged_task_stages.hpp and instantiated once per size (lagged_task_3.cpp, lagged_task_dynamic.cpp), so that
// run_task_3.cpp and run_task_dynamic.cpp (and the paper's engine groups they belong to) do not compile the lagged
// model, its iLQR or its contact design.
#include "finger_lq/task_result.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! The frictionless tap with the lag: the lagged contact design (design_lagged_constrained_lq), the free-phase
//! iLQR on LaggedChainModel, the simulation with the lag (and the delay) on the command path
//! (sim/lagged_policy.hpp), the series (with the command u%d_Nm after the torque) and the summary. Fills res
//! except the total time and the outcome (run_task's).
template <int N>
void run_lagged_task(const TaskSetting<N>& s, StageReporter& report, TaskResult& res);

}  // namespace finger_lq::detail
