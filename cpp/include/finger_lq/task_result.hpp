#pragma once
//! What a run of the tapping task produces (task.hpp runs it): the time series, the iLQR trace
//! and the summary a user looks at first.
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "finger_lq/control/ilqr_settings.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/sim/sim_status.hpp"
#include "finger_lq/task_config.hpp"

namespace finger_lq {

//! Controller ids in the time series.
enum class ControllerId : int { FreeIlqr = 0, ContactLq = 1 };

//! Where the equilibrium posture the controllers used came from.
enum class Theta0Source {
  AsGiven,    //!< contact_phase.theta0_deg itself (it lies on the surface)
  Projected,  //!< projected onto Phi = 0 (contact_phase.project_theta0)
};

inline const char* to_string(Theta0Source s) {
  return s == Theta0Source::Projected ? "projected onto Phi = 0" : "as given";
}

//! Whether the run did what the task is for, whatever the solvers' statuses say: it touched down
//! and was in contact at t_final, held the force and the posture there within the config's
//! success tolerances, and never pulled. TaskResult::ok() needs this and the solvers' statuses.
struct TaskOutcome {
  bool touched_down = false;  //!< a touchdown, and in contact at t_final
  bool force_held = false;    //!< |final_lambda - lambda target| <= success.lambda_tolerance
  bool posture_held = false;  //!< final_posture_error_deg <= success.posture_tolerance_deg
  bool never_pulled = false;  //!< no sample in contact with lambda < 0
  bool succeeded() const { return touched_down && force_held && posture_held && never_pulled; }
  //! What did not hold, in one line ("" when it succeeded).
  std::string failure() const {
    std::string out;
    const auto add = [&](bool held, const char* what) {
      if (!held) out += (out.empty() ? "" : ", ") + std::string(what);
    };
    add(touched_down, "no contact at the end (no touchdown, or lifted off)");
    add(force_held, "the force was not held");
    add(posture_held, "the posture was not held");
    add(never_pulled, "the fingertip pulled on the surface");
    return out;
  }
};

//! The figures a user looks at first. NaN where a quantity does not exist (no contact, ...).
//! Statuses are enums (to_string gives the text the files and Python show); run_task sets every
//! field, and a default-constructed summary is not a success.
struct TaskSummary {
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  // free phase
  IlqrStatus ilqr_status = IlqrStatus::NonFinite;  //!< why the free-phase iLQR stopped
  bool ilqr_converged() const { return ilqr_status == IlqrStatus::Converged; }
  int ilqr_iterations = 0;
  Scalar ilqr_cost = nan;  //!< final cost of eq. 53
  Scalar ilqr_relative_gradient = nan;
  Scalar plan_max_phi = nan;  //!< max Phi of the planned free swing before t_contact [m] (> 0: through the surface)
  //! free_phase.clearance_method augmented_lagrangian (NaN otherwise): max_k (Phi + margin_k) of the plan [m]
  //! (<= free_phase.clearance_tolerance: the margin kept), and the outer loop's multiplier updates and inner solves.
  Scalar plan_max_clearance_violation = nan;
  int clearance_updates = 0;
  int clearance_inner_solves = 0;
  // contact design
  VecX theta0_used;  //!< equilibrium posture the controllers used [rad] (n)
  Theta0Source theta0_source = Theta0Source::AsGiven;
  Scalar theta0_phi = nan;        //!< Phi at the theta0 used [m]
  int reduced_dim = 0;            //!< size of the reduced state xbar (eq. 21)
  //! The relative degrees the design found, per constraint (Definitions 1-2): the constraint's sigma_i and the
  //! control's r_i (the paper's finger: 2 and 2; with the actuator lag 2 and 3, docs/actuator_lag.md).
  std::vector<int> relative_degree_sigma, relative_degree_r;
  int contact_horizon_steps = 0;  //!< N of Theorem 2
  //! The designed loop's spectral radius on the exact (ZOH) linear model, with the gain of the design's first step
  //! (LoopCheck): < 1 stable. `..._design_model`: the same on the design's own discrete model.
  Scalar loop_spectral_radius = nan;
  Scalar loop_design_model_spectral_radius = nan;
  bool loop_stable() const { return loop_spectral_radius < 1; }
  // simulation
  SimStatus sim_status = SimStatus::NonFiniteState;  //!< how the simulation ended (Ok: at t_final)
  Scalar contact_time = nan;                         //!< first touchdown [s]
  Scalar impact_impulse = nan;                       //!< its impulse [N s]
  Scalar approach_velocity = nan;                    //!< normal fingertip velocity just before it [m/s]
  Scalar peak_lambda = nan;                          //!< max lambda in contact [N]
  Scalar final_lambda = nan;                         //!< lambda at t_final [N]
  Scalar final_posture_error_deg = nan;              //!< max_i |theta_i(t_final) - theta0_i| [deg]
  Scalar torque_jump_at_switch = nan;                //!< |tau(t_switch) - tau(t_switch - dt)|_2 [N m]
  Scalar lambda_rise_time = nan;                     //!< 10 % to 90 % of final_lambda after contact [s]
  int pulling_samples = 0;                           //!< samples in contact with lambda < 0
  Scalar first_pull_time = nan;                      //!< [s]
  TaskOutcome outcome;                               //!< the verdict on the tap (success tolerances of the config)
  // point contact with friction (surface.friction > 0; NaN and 0 otherwise)
  Vec2 final_force = Vec2::Constant(nan);  //!< (lambda_n, lambda_t) at t_final in the surface frame [N]
  Scalar force_direction_error_deg = nan;  //!< |angle of final_force - force_angle| [deg]
  Scalar force_magnitude_error = nan;      //!< ||final_force| - lambda target| [N]
  Scalar max_cone_ratio = nan;             //!< max |lambda_t| / (mu lambda_n) over the contact samples (< 1: inside)
  int slip_events = 0;                     //!< the contact started to slide (stick -> slip, or a sliding touchdown)
  int stick_events = 0;                    //!< a slide stopped and stuck again
  int liftoff_events = 0;                  //!< lift-offs (unilateral)
  // receding-horizon re-planning of the free phase (free_phase.replan_every > 0; 0 and NaN otherwise)
  int mpc_replans = 0;            //!< re-plans in the simulation (from the measured state, every replan_every steps)
  int mpc_replan_iterations = 0;  //!< iLQR iterations they took in all
  int mpc_failed_replans = 0;     //!< re-plans whose warm-start rollout blew up (the previous law was kept)
  //! Wall time of one re-plan [s]: median, 99th percentile (nearest rank) and max, against the control period
  //! timing.dt (timings.json "replan_s").
  Scalar time_replan_p50_s = nan, time_replan_p99_s = nan, time_replan_max_s = nan;
  // cost of each stage [s]
  Scalar time_design_s = 0, time_ilqr_s = 0, time_simulation_s = 0, time_total_s = 0;
  //! With contact sensing: the wall time of the contact design at the sensed touchdown [s] (NaN: none), inside
  //! one control period of the simulation (timings.json "touchdown_design_s").
  Scalar time_touchdown_design_s = nan;
};

//! Everything a run produces. `series` has one row per instant and the columns `columns`
//! (SI units, named with them: theta1_rad, tau1_Nm, ...); phase and controller are codes
//! (phase: 0 free, 1 contact; controller: 0 iLQR, 1 constrained LQ).
struct TaskResult {
  TaskConfig config;
  std::vector<std::string> columns;
  MatX series;  //!< (rows x columns)
  std::vector<std::string> trace_columns;
  MatX ilqr_trace;                        //!< per-iteration iLQR trace (iterations x trace_columns)
  std::vector<Scalar> ilqr_cost_history;  //!< cost before the first and after every iteration (the clearance's
                                          //!< augmented Lagrangian: of its last inner solve)
  TaskSummary summary;
  //! The tap succeeded (TaskOutcome) and the solvers did their part.
  bool ok() const {
    return summary.ilqr_converged() && summary.sim_status == SimStatus::Ok && summary.outcome.succeeded();
  }
};

//! Progress callback: a stage name and a fraction in [0, 1].
using TaskProgress = std::function<void(const std::string& stage, double fraction)>;

}  // namespace finger_lq
