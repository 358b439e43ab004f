#pragma once
//! Umbrella header for a C++ controller that embeds the engine: `#include <finger_lq/finger_lq.hpp>`.
//! It covers the whole engine: the model (chain, constraints, dynamics), the controllers (iLQR of
//! Theorem 1, the DAE realisation and Theorem 2's regulator), the hybrid simulator and the task
//! (TaskConfig -> run_task -> TaskResult). Link finger_lq::finger_lq (Eigen only).
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/version.hpp"

#include "finger_lq/model/actuator.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/chain_params.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/integrators.hpp"
#include "finger_lq/model/numdiff.hpp"
#include "finger_lq/model/point_contact.hpp"

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/constrained_lq_rollout.hpp"
#include "finger_lq/control/dae_linearisation.hpp"
#include "finger_lq/control/dae_realisation.hpp"
#include "finger_lq/control/delayed_loop.hpp"
#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_ilqr.hpp"
#include "finger_lq/control/lagged_model.hpp"
#include "finger_lq/control/lagged_penalty.hpp"
#include "finger_lq/control/point_contact_design.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/quadratic_cost.hpp"
#include "finger_lq/control/relative_degree.hpp"
#include "finger_lq/control/landing_speed.hpp"
#include "finger_lq/control/surface_clearance.hpp"

#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/delayed_policy.hpp"
#include "finger_lq/sim/lagged_policy.hpp"
#include "finger_lq/sim/friction_simulator.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"

#include "finger_lq/task.hpp"
#include "finger_lq/task_config.hpp"
#include "finger_lq/task_result.hpp"
