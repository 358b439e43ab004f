// Free and constrained dynamics and the discrete models for n = Dynamic (contact: one constraint), compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/discrete_model.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq {
FINGER_LQ_DYNAMICS_INSTANTIATIONS(, Dynamic)
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(, Dynamic, 1)
FINGER_LQ_DISCRETE_MODEL_INSTANTIATIONS(, Dynamic)
}  // namespace finger_lq
