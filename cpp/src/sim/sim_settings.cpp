// The simulator settings' checks, compiled once.
#include "finger_lq/sim/sim_settings.hpp"

#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"

namespace finger_lq {

void SimSettings::validate() const {
  using detail::fmt;
  using detail::require;
  auto finite_positive = [](Scalar v, const char* field) {
    require(std::isfinite(v) && v > 0,
            std::string("SimSettings: ") + field + " must be finite and > 0, got " + fmt(v),
            std::string(field).substr(0, std::string(field).find(' ')));  // the name without its unit
  };
  finite_positive(dt, "dt [s]");
  require(substeps >= 1, "SimSettings: substeps must be >= 1, got " + std::to_string(substeps), "substeps");
  finite_positive(t_final, "t_final [s]");
  const double ratio = t_final / dt;
  require(ratio < 1e9, "SimSettings: t_final / dt must be < 1e9 steps, got " + fmt(ratio), "t_final");
  require(std::llround(ratio) >= 1 && std::abs(ratio - std::llround(ratio)) <= 1e-6,
          "SimSettings: t_final (" + fmt(t_final) + " s) must be a whole number of control periods dt (" + fmt(dt) +
              " s), got t_final / dt = " + fmt(ratio),
          "t_final");
  finite_positive(event_tolerance, "event_tolerance [s]");
  require(std::isfinite(restitution) && restitution >= 0 && restitution <= 1,
          "SimSettings: restitution must be in [0, 1], got " + fmt(restitution), "restitution");
  require(std::isfinite(min_bounce_velocity) && min_bounce_velocity >= 0,
          "SimSettings: min_bounce_velocity [m/s] must be finite and >= 0, got " + fmt(min_bounce_velocity),
          "min_bounce_velocity");
  require(contact_model == ContactModel::Bilateral || contact_model == ContactModel::Unilateral,
          "SimSettings: contact_model must be Bilateral or Unilateral, got " +
              std::to_string(static_cast<int>(contact_model)),
          "contact_model");
  require(std::isfinite(baumgarte_alpha) && baumgarte_alpha >= 0,
          "SimSettings: baumgarte_alpha [1/s] must be finite and >= 0, got " + fmt(baumgarte_alpha),
          "baumgarte_alpha");
  require(baumgarte_alpha * substep() <= 1,
          "SimSettings: baumgarte_alpha * (dt / substeps) must be <= 1 (RK4 stability of the drift "
          "dynamics), got " +
              fmt(baumgarte_alpha * substep()) + " (alpha = " + fmt(baumgarte_alpha) +
              " 1/s, substep = " + fmt(substep()) + " s)",
          "baumgarte_alpha");
  finite_positive(projection_tolerance, "projection_tolerance [m]");
  require(projection_max_iterations >= 1,
          "SimSettings: projection_max_iterations must be >= 1, got " + std::to_string(projection_max_iterations),
          "projection_max_iterations");
  require(event_max_iterations >= 1,
          "SimSettings: event_max_iterations must be >= 1, got " + std::to_string(event_max_iterations),
          "event_max_iterations");
  require(max_events >= 0, "SimSettings: max_events must be >= 0, got " + std::to_string(max_events), "max_events");
  finite_positive(start_contact_tolerance, "start_contact_tolerance [m]");
}

}  // namespace finger_lq
