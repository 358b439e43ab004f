// Binds the settings of the free phase's extra running terms, which Ilqr takes beside eq. 9's
// cost (bind_ilqr.cpp): the surface clearance (control/surface_clearance.hpp, as a penalty, or as
// a constraint by the augmented Lagrangian of control/clearance_lagrangian.hpp) and the landing
// speed (control/landing_speed.hpp). Names and defaults are the C++ structs'.
#include <nanobind/stl/string.h>

#include "bindings.hpp"
#include "finger_lq/control/clearance_lagrangian.hpp"
#include "finger_lq/control/landing_speed_settings.hpp"
#include "finger_lq/control/surface_clearance_settings.hpp"
#include "repr.hpp"

namespace finger_lq::python {

void bind_free_terms(nb::module_& m) {
  nb::class_<SurfaceClearanceSettings>(
      m, "SurfaceClearanceSettings",
      "The free phase's clearance from the surface: c_k = Phi(H(theta_k)) + margin_k <= 0 with\n"
      "margin_k = margin * min(1, (t_N - t_k) / ramp). As a penalty (Ilqr.set_surface_clearance) the term is\n"
      "dt w/2 max(0, c_k)^2; as a constraint (Ilqr.solve_with_clearance) only weight > 0 matters.")
      .def(
          "__init__",
          [](SurfaceClearanceSettings* s, Scalar weight, Scalar margin, Scalar ramp) {
            new (s) SurfaceClearanceSettings{weight, margin, ramp};
          },
          nb::arg("weight") = SurfaceClearanceSettings().weight, nb::arg("margin") = SurfaceClearanceSettings().margin,
          nb::arg("ramp") = SurfaceClearanceSettings().ramp)
      .def_rw("weight", &SurfaceClearanceSettings::weight, "w [1/(s m^2)]: 0 = off")
      .def_rw("margin", &SurfaceClearanceSettings::margin, "[m] kept from the surface away from the horizon's end")
      .def_rw("ramp", &SurfaceClearanceSettings::ramp, "[s] the margin shrinks to 0 over the horizon's last ramp")
      .def_prop_ro("enabled", &SurfaceClearanceSettings::enabled)
      .def(
          "validate", [](const SurfaceClearanceSettings& s) { s.validate(); },
          "Raises finger_lq.InvalidArgument (a ValueError) naming the field if a value is out of range.")
      .def("__repr__", [](const SurfaceClearanceSettings& s) {
        return Repr("SurfaceClearanceSettings")("weight", s.weight)("margin", s.margin)("ramp", s.ramp).str();
      });

  nb::class_<LandingSpeedSettings>(
      m, "LandingSpeedSettings",
      "The free phase's soft-landing term: the fingertip's normal speed weighted within band of the surface.")
      .def(
          "__init__",
          [](LandingSpeedSettings* s, Scalar weight, Scalar band) { new (s) LandingSpeedSettings{weight, band}; },
          nb::arg("weight") = LandingSpeedSettings().weight, nb::arg("band") = LandingSpeedSettings().band)
      .def_rw("weight", &LandingSpeedSettings::weight, "w [s/m^2]: 0 = off")
      .def_rw("band", &LandingSpeedSettings::band, "b [m]: whole within b of the surface, fading to 0 at 2 b")
      .def_prop_ro("enabled", &LandingSpeedSettings::enabled)
      .def(
          "validate", [](const LandingSpeedSettings& s) { s.validate(); },
          "Raises finger_lq.InvalidArgument (a ValueError) naming the field if a value is out of range.")
      .def("__repr__", [](const LandingSpeedSettings& s) {
        return Repr("LandingSpeedSettings")("weight", s.weight)("band", s.band).str();
      });

  nb::class_<ClearanceLagrangianSettings>(
      m, "ClearanceLagrangianSettings",
      "The augmented Lagrangian's outer loop around the iLQR (method of multipliers, as in ALTRO): rho starts at\n"
      "penalty_init and grows by penalty_factor when the violation did not shrink by shrink; the inner solves\n"
      "are loose (loose_cost_tolerance) until the constraint holds to tolerance [m].")
      .def(nb::init<>())
      .def_rw("tolerance", &ClearanceLagrangianSettings::tolerance, "[m] the plan may violate c_k <= 0 by at most this")
      .def_rw("penalty_init", &ClearanceLagrangianSettings::penalty_init, "rho of the first solve [1/(s m^2)]")
      .def_rw("penalty_factor", &ClearanceLagrangianSettings::penalty_factor, "> 1")
      .def_rw("penalty_max", &ClearanceLagrangianSettings::penalty_max, "[1/(s m^2)]")
      .def_rw("shrink", &ClearanceLagrangianSettings::shrink, "in (0, 1)")
      .def_rw("loose_cost_tolerance", &ClearanceLagrangianSettings::loose_cost_tolerance, ">= 0")
      .def_rw("max_updates", &ClearanceLagrangianSettings::max_updates, "multiplier updates at most, in [0, 1000]")
      .def(
          "validate", [](const ClearanceLagrangianSettings& s) { s.validate(); },
          "Raises finger_lq.InvalidArgument (a ValueError) naming the field if a value is out of range.")
      .def("__repr__", [](const ClearanceLagrangianSettings& s) {
        return Repr("ClearanceLagrangianSettings")("tolerance", s.tolerance)("penalty_init", s.penalty_init)(
                   "penalty_factor", s.penalty_factor)("max_updates", s.max_updates)
            .str();
      });

  nb::class_<ClearanceLagrangianOutcome>(m, "ClearanceLagrangianOutcome",
                                         "How the augmented Lagrangian's outer loop ended.")
      .def_ro("updates", &ClearanceLagrangianOutcome::updates, "multiplier updates made")
      .def_ro("inner_solves", &ClearanceLagrangianOutcome::inner_solves, "iLQR solves")
      .def_ro("inner_iterations", &ClearanceLagrangianOutcome::inner_iterations,
              "accepted iLQR iterations over all solves")
      .def_ro("max_violation", &ClearanceLagrangianOutcome::max_violation, "max_k c_k(x_k) of the plan [m]")
      .def_ro("penalty", &ClearanceLagrangianOutcome::penalty, "rho of the last solve [1/(s m^2)]")
      .def_ro("satisfied", &ClearanceLagrangianOutcome::satisfied,
              "max_violation <= tolerance and the last solve converged")
      .def_ro("last_status", &ClearanceLagrangianOutcome::last_status, "the last inner solve's IlqrStatus")
      .def("__repr__", [](const ClearanceLagrangianOutcome& o) {
        return Repr("ClearanceLagrangianOutcome")("satisfied", o.satisfied)("updates", o.updates)(
                   "inner_solves", o.inner_solves)("inner_iterations", o.inner_iterations)(
                   "max_violation", o.max_violation)("penalty", o.penalty)
            .str();
      });
}

}  // namespace finger_lq::python
