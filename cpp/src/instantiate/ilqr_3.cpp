// The free-phase iLQR (Theorem 1), its feedback policy and the clearance penalty for n = 3,
// compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/landing_speed.hpp"
#include "finger_lq/control/surface_clearance.hpp"

namespace finger_lq {
FINGER_LQ_ILQR_INSTANTIATIONS(, 3)
FINGER_LQ_POLICY_INSTANTIATIONS(, 3)
FINGER_LQ_CLEARANCE_INSTANTIATIONS(, 3)
FINGER_LQ_LANDING_INSTANTIATIONS(, 3)
}  // namespace finger_lq
