// The chain (M, C, G, kinematics) for n = 3 and Dynamic, compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/model/chain.hpp"

namespace finger_lq {
FINGER_LQ_CHAIN_INSTANTIATIONS(, 3)
FINGER_LQ_CHAIN_INSTANTIATIONS(, Dynamic)
}  // namespace finger_lq
