// The contact dynamics, the contact design (eqs. 19-31) and its real-time controller for run-time
// n and m (the Python bindings' sizes), compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/dae_linearisation.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq {
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(, Dynamic, Dynamic)
FINGER_LQ_LINEARISATION_INSTANTIATIONS(, Dynamic, Dynamic)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(, Dynamic, Dynamic)
}  // namespace finger_lq
