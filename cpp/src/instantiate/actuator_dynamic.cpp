// The actuator lag's discrete model and lagged contact design and the free-phase iLQR on it (issue 18) for run-time sizes, compiled once
// (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_ilqr.hpp"
#include "finger_lq/control/lagged_model.hpp"

namespace finger_lq {
FINGER_LQ_LAGGED_MODEL_INSTANTIATIONS(, Dynamic)
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(, Dynamic, Dynamic)
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(, Dynamic, 1)  // the task on a line, n at run time
FINGER_LQ_LAGGED_ILQR_DYNAMIC_INSTANTIATIONS()
}  // namespace finger_lq
