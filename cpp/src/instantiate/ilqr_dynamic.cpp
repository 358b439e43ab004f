// The free-phase iLQR (Theorem 1), its feedback policy and the clearance penalty for n = Dynamic,
// compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/landing_speed.hpp"
#include "finger_lq/control/surface_clearance.hpp"

namespace finger_lq {
FINGER_LQ_ILQR_INSTANTIATIONS(, Dynamic)
FINGER_LQ_POLICY_INSTANTIATIONS(, Dynamic)
FINGER_LQ_CLEARANCE_INSTANTIATIONS(, Dynamic)
FINGER_LQ_LANDING_INSTANTIATIONS(, Dynamic)
}  // namespace finger_lq
