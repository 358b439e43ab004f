// The hybrid simulator for n = 3 on a line surface, compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/sim/hybrid_simulator.hpp"

namespace finger_lq {
FINGER_LQ_SIMULATOR_INSTANTIATIONS(, 3, 1)
}  // namespace finger_lq
