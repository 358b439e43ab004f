#pragma once
// run_task's third stage: the hybrid simulation, the iLQR law until t_switch and the contact law after it.
#include "contact_design_stage.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"
#include "delayed_run.hpp"
#include "sensed_contact.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! The simulator's settings of the task's tap (timing.*, surface.restitution, surface.contact).
inline SimSettings tap_sim_settings(const TaskConfig& cfg) {
  SimSettings ss;
  ss.dt = cfg.dt;
  ss.substeps = cfg.substeps;
  ss.t_final = cfg.t_final;
  ss.restitution = cfg.restitution;
  ss.contact_model = cfg.contact_model;
  return ss;
}

//! The simulation's progress report, called with each control step k: a long simulation reports every 1000 steps
//! (a caller may stop it there), whichever law runs. Shared by the paper's tap and the lagged one.
inline auto simulation_progress(StageReporter& report, int steps) {
  return [&report, steps](int k) {
    if (k > 0 && k % 1000 == 0) report("simulation", 0.6 + 0.35 * k / steps);
  };
}

//! Simulates the tap on the real surface (the modelled one shifted by surface_shift) from the start state.
//! With contact sensing, `design_seconds` (if given) receives the wall time of the design at the touchdown.
//! `free_policy`: the free phase's law, feedback(x, k) -> torque: the plan's FeedbackPolicy, or its re-planning
//! (FreePhaseMpc, free_phase_mpc.hpp), called once per control step until the switch.
template <int N, class FreeLaw>
Trajectory<N, 1> simulate_tap(const TaskSetting<N>& s, FreeLaw& free_policy, const ContactStage<N>& contact,
                              StageReporter& report, double* design_seconds = nullptr) {
  report("simulation", 0.6);
  const TaskConfig& cfg = s.cfg;
  const HybridSimulator<N, 1> sim(s.chain, s.real_surface, tap_sim_settings(cfg));
  const auto report_step = simulation_progress(report, s.steps);
  auto policy = make_switched<N>(
      [&](const Vec<state_dim(N)>& x, Scalar, int k) {
        report_step(k);
        return free_policy.feedback(x, k);
      },
      [&](const Vec<state_dim(N)>& x, Scalar, int k) {
        report_step(k);
        return contact.controller.compute(x, k - contact.k_start);
      },
      s.k_switch, static_cast<int>(ControllerId::FreeIlqr), static_cast<int>(ControllerId::ContactLq));
  Trajectory<N, 1> traj;
  sim.prepare(traj);
  if (cfg.contact_switch == ContactSwitch::Time) {
    run_with_delay(s, sim, policy, traj);
    return traj;
  }
  // Contact sensing: the touchdown is sensed at the first control instant after the simulator recorded it
  // (traj.events, filled as the run goes), and the contact law takes over there if t_switch has not come yet.
  // A command delay (actuator.delay) acts on the commands, not on the sensing.
  SensedContact<N> sensed(s, contact);
  auto sensing_policy = [&](const Vec<state_dim(N)>& x, Scalar, int k) {
    report_step(k);
    if (!sensed.touched() && traj.first(EventKind::Touchdown) != nullptr) sensed.on_touchdown(x, k);
    if (k < s.k_switch && !sensed.touched())
      return Command<N>{free_policy.feedback(x, k), static_cast<int>(ControllerId::FreeIlqr)};
    return Command<N>{sensed.torque(x, k), static_cast<int>(ControllerId::ContactLq)};
  };
  run_with_delay(s, sim, sensing_policy, traj);
  if (design_seconds) *design_seconds = sensed.design_seconds();
  return traj;
}

}  // namespace finger_lq::detail
