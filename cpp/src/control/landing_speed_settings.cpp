// LandingSpeedSettings' checks, compiled once.
#include "finger_lq/control/landing_speed_settings.hpp"

#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"

namespace finger_lq {

void LandingSpeedSettings::validate(const char* where) const {
  detail::require(
      std::isfinite(weight) && weight >= 0,
      std::string(where) + ": free_phase.landing_weight must be >= 0 and finite, got " + detail::fmt(weight),
      "free_phase.landing_weight");
  detail::require(std::isfinite(band) && band > 0,
                  std::string(where) + ": free_phase.landing_band must be > 0 and finite, got " + detail::fmt(band),
                  "free_phase.landing_band");
}

}  // namespace finger_lq
