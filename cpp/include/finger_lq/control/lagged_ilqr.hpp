#pragma once
//! The free-phase iLQR (Theorem 1) on the finger with the actuator lag (issue 18): IlqrSolver on LaggedChainModel,
//! state z = (theta, thetadot, tau) (3n), control the command u (n). A header of its own, so that ilqr.hpp (and the
//! paper's engine groups that include it) do not see the lagged model: its explicit instantiations for n = 3 and
//! Dynamic live in the library's `actuator` unity group (config.hpp, cpp/src/instantiate/actuator_*.cpp).
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/lagged_model.hpp"

namespace finger_lq {

// For fixed N the workspace and the feedback policy of (3n, n) are new types; for Dynamic they are the chain's
// (state_dim(Dynamic) = lagged_state_dim(Dynamic)), already instantiated with ilqr.hpp's, so only the solver is.
#define FINGER_LQ_LAGGED_ILQR_INSTANTIATIONS(EXTERN, N)        \
  EXTERN template struct IlqrWorkspace<lagged_state_dim(N), N>; \
  EXTERN template class FeedbackPolicy<lagged_state_dim(N), N>; \
  EXTERN template class IlqrSolver<LaggedChainModel<N>>;
#define FINGER_LQ_LAGGED_ILQR_DYNAMIC_INSTANTIATIONS(EXTERN) EXTERN template class IlqrSolver<LaggedChainModel<Dynamic>>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_LAGGED_ILQR_INSTANTIATIONS(extern, 3)
FINGER_LQ_LAGGED_ILQR_DYNAMIC_INSTANTIATIONS(extern)
#endif

}  // namespace finger_lq
