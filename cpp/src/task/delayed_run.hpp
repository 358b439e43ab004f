#pragma once
// The task's simulation run with the actuator's transport delay (actuator.delay, issue 18): the controllers'
// command of step k acts at step k + d. Shared by the frictionless and the friction stage.
#include "finger_lq/sim/delayed_policy.hpp"
#include "finger_lq/task_result.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! sim.run(x_start, policy, traj), with the command delayed by cfg.actuator_delay. Before the first delayed
//! command arrives the joints hold the torque that keeps the start posture at rest against gravity (none in the
//! paper's horizontal plane), tagged as the free phase's controller: the series' controller column stays
//! 0 = free, 1 = contact.
template <int N, class Sim, class Policy, class Traj>
void run_with_delay(const TaskSetting<N>& s, const Sim& sim, Policy& policy, Traj& traj) {
  const int d = s.cfg.actuator_delay_steps();
  if (d == 0) {
    sim.run(s.x_start(), policy, traj);
    return;
  }
  auto delayed = make_delayed<N>([&policy](const Vec<state_dim(N)>& x, Scalar t, int k) { return policy(x, t, k); },
                                 d, Vec<N>(s.chain.gravity(Vec<N>(s.cfg.theta_start))),
                                 static_cast<int>(ControllerId::FreeIlqr));
  sim.run(s.x_start(), delayed, traj);
}

}  // namespace finger_lq::detail
