// The actuator lag's discrete model and lagged contact design and the free-phase iLQR on it (issue 18) for n = 3, compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_ilqr.hpp"
#include "finger_lq/control/lagged_model.hpp"

namespace finger_lq {
FINGER_LQ_LAGGED_MODEL_INSTANTIATIONS(, 3)
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(, 3, 1)
FINGER_LQ_LAGGED_ILQR_INSTANTIATIONS(, 3)
}  // namespace finger_lq
