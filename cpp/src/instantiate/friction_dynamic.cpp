// The point contact with friction for any number of links (n = Dynamic): the pinned fingertip's contact dynamics,
// linearisation, design and controller (m = 2), the point-contact design about a force vector and the friction
// simulator, compiled once (config.hpp). Its own unity group, beside friction_3, so that adding it did not
// recompile the run-time-sized engine.
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/dae_linearisation.hpp"
#include "finger_lq/control/point_contact_design.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/sim/friction_simulator.hpp"

namespace finger_lq {
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(, Dynamic, 2)
FINGER_LQ_LINEARISATION_INSTANTIATIONS(, Dynamic, 2)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(, Dynamic, 2)
FINGER_LQ_POINT_CONTACT_DESIGN_INSTANTIATIONS(, Dynamic)
FINGER_LQ_FRICTION_SIMULATOR_INSTANTIATIONS(, Dynamic)
}  // namespace finger_lq
