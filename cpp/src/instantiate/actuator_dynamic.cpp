// The actuator lag's discrete model and lagged contact design (issue 18) for run-time sizes, compiled once
// (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/control/lagged_model.hpp"

namespace finger_lq {
FINGER_LQ_LAGGED_MODEL_INSTANTIATIONS(, Dynamic)
FINGER_LQ_LAGGED_CONTACT_INSTANTIATIONS(, Dynamic, Dynamic)
}  // namespace finger_lq
