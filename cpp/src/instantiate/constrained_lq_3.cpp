// The contact design (eqs. 19-31) and its real-time controller for n = 3, compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/dae_linearisation.hpp"

namespace finger_lq {
FINGER_LQ_LINEARISATION_INSTANTIATIONS(, 3, 1)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(, 3, 1)
}  // namespace finger_lq
