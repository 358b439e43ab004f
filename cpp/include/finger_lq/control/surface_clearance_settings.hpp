#pragma once
//! Settings of the free phase's surface-clearance penalty (surface_clearance.hpp says what it does).
#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! How the free phase keeps its clearance: the constraint c_k = Phi + margin_k <= 0 by an augmented Lagrangian
//! (clearance_lagrangian.hpp; the default), or the one-sided penalty of surface_clearance.hpp.
enum class ClearanceMethod { AugmentedLagrangian, Penalty };
//! Every method, the default first (the task files' order); names are to_string's.
inline constexpr ClearanceMethod kClearanceMethods[] = {ClearanceMethod::AugmentedLagrangian, ClearanceMethod::Penalty};
inline const char* to_string(ClearanceMethod m) {
  return m == ClearanceMethod::Penalty ? "penalty" : "augmented_lagrangian";
}

//! Settings of the clearance penalty; weight 0 turns it off (the paper's cost).
struct SurfaceClearanceSettings {
  Scalar weight = 0;     //!< w [1/(s m^2)]: 0 = off
  Scalar margin = 1e-3;  //!< m: distance kept from the surface away from the end of the horizon
  Scalar ramp = 0.15;    //!< s: the margin shrinks to 0 over the last `ramp` of the horizon

  bool enabled() const { return weight > 0; }
  //! InvalidArgument names the field.
  void validate(const char* where = "SurfaceClearanceSettings") const;
};

}  // namespace finger_lq
