#pragma once
//! The tapping task of section IV as one function shared by every front end:
//! TaskConfig -> run_task() -> TaskResult.
//!
//! 1. Contact design (Theorem 2) at the equilibrium (theta0, lambda0), over the window the config
//!    names (switch-to-end by default, or the paper's 500-600 ms).
//! 2. Free phase (Theorem 1): iLQR from the start posture to x* = (theta0 used, 0) in
//!    t_contact / dt explicit-Euler steps (eq. 53).
//! 3. Hybrid simulation: the iLQR feedback law u_k - K_k (x - x_k) from t = 0, the constrained-LQ
//!    controller from t_switch (before contact: it sees xbar = V2^T (x - x0) and already applies
//!    u0 = J_Phi^T lambda0), RK4 substeps, the contact event located inside the step, a plastic
//!    (or restitution) impact, then the DAE with drift control until t_final.
//! 4. The time series (one row per control instant, plus the contact instant before and after
//!    the impact) and a summary.
#include "finger_lq/task_config.hpp"
#include "finger_lq/task_result.hpp"

namespace finger_lq {

//! Runs the task (validating the config first: InvalidArgument names the field). The paper's
//! 3-link finger runs on fixed-size matrices; other chains at run-time size. Solver trouble is
//! reported in the summary (ilqr_status, sim_status), not thrown. Compiled in the library.
TaskResult run_task(const TaskConfig& config, const TaskProgress& progress = nullptr);

}  // namespace finger_lq
