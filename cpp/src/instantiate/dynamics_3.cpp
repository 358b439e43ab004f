// Free and constrained dynamics and the discrete models for n = 3 (contact: one constraint), compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq {
FINGER_LQ_DYNAMICS_INSTANTIATIONS(, 3)
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(, 3, 1)
FINGER_LQ_DISCRETE_MODEL_INSTANTIATIONS(, 3)
}  // namespace finger_lq
