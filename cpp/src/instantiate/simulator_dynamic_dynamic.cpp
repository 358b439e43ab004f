// The hybrid simulator for run-time n and m (the Python bindings' sizes), compiled once (config.hpp).
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/sim/hybrid_simulator.hpp"

namespace finger_lq {
FINGER_LQ_SIMULATOR_INSTANTIATIONS(, Dynamic, Dynamic)
}  // namespace finger_lq
