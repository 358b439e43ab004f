#pragma once
// run_task for one compile-time size (3 or Dynamic), as its named stages (task.hpp): each size is
// instantiated once, in run_task_3.cpp and run_task_dynamic.cpp.
#include <chrono>

#include "contact_design_stage.hpp"
#include "friction_stage.hpp"
#include "free_phase_mpc.hpp"
#include "free_phase_stage.hpp"
#include "lagged_task.hpp"
#include "simulation_stage.hpp"
#include "summary_stage.hpp"
#include "task_setting.hpp"

namespace finger_lq {

namespace detail {

template <int N>
TaskResult run_task_fixed(const TaskConfig& cfg, const TaskProgress& progress) {
  using clock = std::chrono::steady_clock;
  const auto seconds_since = [](clock::time_point t0) {
    return std::chrono::duration<double>(clock::now() - t0).count();
  };
  const auto t_start = clock::now();
  StageReporter report(progress);
  TaskResult res;
  res.config = cfg;
  const TaskSetting<N> setting(res.config);
  TaskSummary& sum = res.summary;
  if (cfg.free_replan_every > 0 && (cfg.actuator_time_constant > 0 || cfg.friction > 0))
    throw InvalidArgument("task: free_phase.replan_every > 0 is for the frictionless line without actuator lag "
                          "(surface.friction 0, actuator.time_constant 0): the friction and lagged tasks do not "
                          "re-plan",
                          "free_phase.replan_every");
  if (cfg.actuator_time_constant > 0) {  // the actuator lag (issue 18): its own stages, on z = (theta, thetadot, tau)
    if (cfg.friction > 0)
      throw InvalidArgument("task: actuator.time_constant > 0 is for the frictionless line (surface.friction 0): the "
                            "friction task's design has no torque state",
                            "actuator.time_constant");
    if (cfg.contact_switch != ContactSwitch::Time)
      throw InvalidArgument("task: actuator.time_constant > 0 needs contact_phase.switch: time (the touchdown-sensing "
                            "law has no torque state)",
                            "actuator.time_constant");
    run_lagged_task(setting, report, res);
    sum.time_total_s = seconds_since(t_start);
    report("done", 1);
    return res;
  }
  if (cfg.friction > 0) {  // the point contact with friction (issue 19): its own design, simulation and summary
    if (cfg.contact_switch != ContactSwitch::Time)
      throw InvalidArgument("task: contact_phase.switch: touchdown_or_time is for the frictionless line (surface."
                            "friction 0); with friction the switch is at timing.t_switch",
                            "contact_phase.switch");
    run_friction_task(setting, report, res);
    sum.time_total_s = seconds_since(t_start);
    report("done", 1);
    return res;
  }

  auto t0 = clock::now();
  const ContactStage<N> contact = design_contact(setting, report, sum);
  sum.time_design_s = seconds_since(t0);

  t0 = clock::now();
  FreePhaseProblem<N> free_problem(setting, contact.design.linearisation.x0);
  const auto free_policy = plan_free_phase(free_problem, setting, report, res);
  sum.time_ilqr_s = seconds_since(t0);

  t0 = clock::now();
  Trajectory<N, 1> traj;
  if (cfg.free_replan_every > 0) {  // receding-horizon re-planning from the plan (issue 15, item 4)
    FreePhaseMpc<N> mpc(free_problem.solver, cfg.free_replan_every, cfg.free_replan_iterations);
    traj = simulate_tap(setting, mpc, contact, report, &sum.time_touchdown_design_s);
    mpc.record(sum);
  } else {
    traj = simulate_tap(setting, free_policy, contact, report, &sum.time_touchdown_design_s);
  }
  sum.time_simulation_s = seconds_since(t0);

  report("summary", 0.95);
  summarise(setting, traj, res);
  sum.time_total_s = seconds_since(t_start);
  report("done", 1);
  return res;
}

}  // namespace detail

extern template TaskResult detail::run_task_fixed<3>(const TaskConfig&, const TaskProgress&);
extern template TaskResult detail::run_task_fixed<Dynamic>(const TaskConfig&, const TaskProgress&);

}  // namespace finger_lq
