// SurfaceClearanceSettings' checks, compiled once.
#include "finger_lq/control/surface_clearance_settings.hpp"

#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"

namespace finger_lq {

void SurfaceClearanceSettings::validate(const char* where) const {
  detail::require(
      std::isfinite(weight) && weight >= 0,
      std::string(where) + ": free_phase.clearance_weight must be >= 0 and finite, got " + detail::fmt(weight),
      "free_phase.clearance_weight");
  detail::require(
      std::isfinite(margin) && margin >= 0,
      std::string(where) + ": free_phase.clearance_margin must be >= 0 and finite, got " + detail::fmt(margin),
      "free_phase.clearance_margin");
  detail::require(std::isfinite(ramp) && ramp > 0,
                  std::string(where) + ": free_phase.clearance_ramp must be > 0 and finite, got " + detail::fmt(ramp),
                  "free_phase.clearance_ramp");
}

}  // namespace finger_lq
