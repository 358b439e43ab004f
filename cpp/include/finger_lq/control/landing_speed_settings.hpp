#pragma once
//! Settings of the free phase's soft-landing term (landing_speed.hpp says what it does).
#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! Settings of the soft-landing term; weight 0 turns it off (the paper's cost).
struct LandingSpeedSettings {
  Scalar weight = 0;   //!< w [s/m^2]: 0 = off
  Scalar band = 3e-3;  //!< b [m]: the term is whole within b of the surface and fades to 0 at 2 b

  bool enabled() const { return weight > 0; }
  //! InvalidArgument names the field.
  void validate(const char* where = "LandingSpeedSettings") const;
};

}  // namespace finger_lq
