// The actuator lag's discrete model and lagged contact design (issue 18) for n = 3, compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_model.hpp"

namespace finger_lq {
FINGER_LQ_LAGGED_MODEL_INSTANTIATIONS(, 3)
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(, 3, 1)
}  // namespace finger_lq
