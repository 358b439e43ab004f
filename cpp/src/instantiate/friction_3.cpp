// The point contact with friction for n = 3: its contact design (Theorem 2 with m = 2 and a force-vector
// reference) and the friction simulator, compiled once (config.hpp). Its own unity group, so that adding
// it did not recompile the n = 3 engine.
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/point_contact_design.hpp"
#include "finger_lq/sim/friction_simulator.hpp"

namespace finger_lq {
FINGER_LQ_POINT_CONTACT_DESIGN_INSTANTIATIONS(, 3)
FINGER_LQ_FRICTION_SIMULATOR_INSTANTIATIONS(, 3)
}  // namespace finger_lq
