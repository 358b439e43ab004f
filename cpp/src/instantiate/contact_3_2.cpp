// The pinned fingertip of the paper's finger (n = 3, m = 2: the fingertip held in both directions, the
// point contact): its contact dynamics, linearisation, design and controller, compiled once
// (config.hpp). The tests' m = 2 oracles use it; as its own file it compiles beside the m = 1 ones.
#define FINGER_LQ_INSTANTIATING
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/dae_linearisation.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq {
FINGER_LQ_CONTACT_DYNAMICS_INSTANTIATIONS(, 3, 2)
FINGER_LQ_LINEARISATION_INSTANTIATIONS(, 3, 2)
FINGER_LQ_CONSTRAINED_LQ_INSTANTIATIONS(, 3, 2)
}  // namespace finger_lq
