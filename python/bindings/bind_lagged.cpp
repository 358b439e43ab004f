// Binds the contact design of Theorem 2 for the finger with a first-order torque lag (issue 18): ActuatorParams,
// LaggedTerminalWeights, the lagged linearisation, design and controller, for run-time n and m (the run-time-sized
// instantiation the library compiles once). The state is z = (theta, thetadot, tau) (3n), the control the command
// u (n); docs/actuator_lag.md derives the model. Marshalling only: sizes are checked here, numerics live in C++.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>

#include "bindings.hpp"
#include "finger_lq/control/lagged_contact_design.hpp"
#include "finger_lq/model/actuator.hpp"
#include "repr.hpp"

namespace finger_lq::python {

namespace {
using ChainX = Chain<Dynamic>;
using ConstraintX = Constraint<Dynamic>;
using LaggedLinX = LaggedDaeLinearisation<Dynamic, Dynamic>;
using LaggedDesignX = LaggedConstrainedLqDesign<Dynamic, Dynamic>;
using LaggedControllerX = LaggedConstrainedLqController<Dynamic, Dynamic>;
}  // namespace

void bind_lagged(nb::module_& m) {
  nb::class_<ActuatorParams>(m, "ActuatorParams",
                             "The actuator between the command u and the joint torque tau: a first-order lag "
                             "tau' = (u - tau) / T (time_constant T > 0), or the paper's direct torque (T = 0).")
      .def(nb::init<>())
      .def_rw("time_constant", &ActuatorParams::time_constant, "T [s], >= 0; 0: tau = u (the paper)")
      .def_rw("delay_steps", &ActuatorParams::delay_steps,
              "pure command delay in control periods, >= 0 (the lagged design needs 0)")
      .def_static("direct", &ActuatorParams::direct, "The paper's direct torque (T = 0, no delay).")
      .def_static("lag", &ActuatorParams::lag, nb::arg("time_constant"), "A first-order lag of time constant T [s].")
      .def_prop_ro("has_lag", &ActuatorParams::has_lag)
      .def("validate", &ActuatorParams::validate, "Raises InvalidArgument naming the field.")
      .def("__repr__", [](const ActuatorParams& a) {
        return Repr("ActuatorParams")("time_constant", a.time_constant)("delay_steps", a.delay_steps).str();
      });

  nb::class_<LaggedTerminalWeights>(
      m, "LaggedTerminalWeights",
      "Terminal terms of the lagged design (docs/actuator_lag.md, 'Rest at t_final'): torque weights tau_N - tau0, "
      "force weights the last control period's lambda_{N-1} - lambda_ref. none() is eq. 18 as for the chain; "
      "at_rest() (unit weights) is what the task uses.")
      .def(nb::init<>())
      .def(
          "__init__",
          [](LaggedTerminalWeights* p, Scalar torque, Scalar force) { new (p) LaggedTerminalWeights{torque, force}; },
          nb::arg("torque"), nb::arg("force"))
      .def_rw("torque", &LaggedTerminalWeights::torque, "w_tau [1/(N m)^2], >= 0")
      .def_rw("force", &LaggedTerminalWeights::force, "w_lambda [1/N^2], >= 0")
      .def_static("none", &LaggedTerminalWeights::none)
      .def_static("at_rest", &LaggedTerminalWeights::at_rest)
      .def("validate", &LaggedTerminalWeights::validate, "Raises InvalidArgument naming terminal.torque or .force.")
      .def("__repr__", [](const LaggedTerminalWeights& w) {
        return Repr("LaggedTerminalWeights")("torque", w.torque)("force", w.force).str();
      });

  nb::class_<LaggedLinX>(m, "LaggedDaeLinearisation",
                         "The linearised DAE with the lag (docs/actuator_lag.md): z = (theta, thetadot, tau) (3n); "
                         "A = [[A_chain, B_chain], [0, (1 - dt/T) I]], B = [0; (dt/T) I], C = [C_chain; 0], "
                         "D = [D_chain, 0], with the chain's eqs. 19-20 in `base`.")
      .def_ro("base", &LaggedLinX::base, "the chain's own linearisation at (theta0, 0, lambda0), torque tau0 = u0")
      .def_ro("actuator", &LaggedLinX::actuator)
      .def_ro("dt", &LaggedLinX::dt)
      .def_ro("x0", &LaggedLinX::x0, "z0 = (theta0, 0, tau0) (3n,)")
      .def_ro("u0", &LaggedLinX::u0, "equilibrium command = tau0 [N m] (n,)")
      .def_ro("lambda0", &LaggedLinX::lambda0, "[N] (m,)")
      .def_ro("F_x", &LaggedLinX::F_x)
      .def_ro("F_u", &LaggedLinX::F_u)
      .def_ro("F_lambda", &LaggedLinX::F_lambda)
      .def_ro("A", &LaggedLinX::A)
      .def_ro("B", &LaggedLinX::B)
      .def_ro("C", &LaggedLinX::C)
      .def_ro("D", &LaggedLinX::D)
      .def("__repr__", [](const LaggedLinX& l) {
        return Repr("LaggedDaeLinearisation")("x0", l.x0)("lambda0", l.lambda0)("time_constant",
                                                                               l.actuator.time_constant)
            .str();
      });

  nb::class_<LaggedDesignX>(m, "LaggedConstrainedLqDesign",
                            "Theorem 2 on the lagged model: linearisation, realisation (sigma_i = 2, r_i = 3, "
                            "Ebar = 0), reduced cost, Riccati sweep, steady state and loop check.")
      .def_ro("settings", &LaggedDesignX::settings, "the weights used, padded to z (3n)")
      .def_ro("actuator", &LaggedDesignX::actuator)
      .def_ro("terminal", &LaggedDesignX::terminal)
      .def_ro("P_last", &LaggedDesignX::P_last, "the extra weight on lambda_{N-1}: terminal.force I (m, m)")
      .def_ro("linearisation", &LaggedDesignX::linearisation)
      .def_ro("realisation", &LaggedDesignX::realisation)
      .def_ro("cost", &LaggedDesignX::cost)
      .def_ro("riccati", &LaggedDesignX::riccati)
      .def_ro("steady_state", &LaggedDesignX::steady_state)
      .def_prop_ro("horizon", &LaggedDesignX::horizon)
      .def_prop_ro("reduced_dim", &LaggedDesignX::reduced_dim)
      .def("reduced_state", &LaggedDesignX::reduced_state, nb::arg("z"), "zbar = V2^T (z - z0)")
      .def("control", &LaggedDesignX::control, nb::arg("z"), nb::arg("k"), "u0 + delta u_k (eq. 24) [N m] (n,)")
      .def("predicted_lambda", &LaggedDesignX::predicted_lambda, nb::arg("z"), nb::arg("u"), "eq. 22 [N] (m,)")
      .def("predicted_cost", &LaggedDesignX::predicted_cost, nb::arg("z"), "optimal cost from z at k = 0")
      .def("full_state_gain", &LaggedDesignX::full_state_gain, nb::arg("k"), "Kx_k V2^T (n, 3n)")
      .def_prop_ro(
          "loop_spectral_radius", [](const LaggedDesignX& d) { return d.loop.spectral_radius; },
          "rho of the designed loop on the exact model (< 1 stable; the design-time check)")
      .def("__repr__", [](const LaggedDesignX& d) {
        return Repr("LaggedConstrainedLqDesign")("horizon", d.horizon())("reduced_dim", d.reduced_dim())(
                   "time_constant", d.actuator.time_constant)("x0", d.linearisation.x0)
            .str();
      });

  m.def(
      "design_lagged_constrained_lq",
      [](const ChainX& c, const ConstraintX& k, const VecX& theta0, const VecX& lambda0, const ActuatorParams& actuator,
         const ConstrainedLqSettings& s, const LaggedTerminalWeights& terminal) {
        check_vector(theta0, c.dof(), "design_lagged_constrained_lq", "theta0");
        check_vector(lambda0, k.count(), "design_lagged_constrained_lq", "lambda0");
        nb::gil_scoped_release release;
        return design_lagged_constrained_lq(c, k, theta0, lambda0, actuator, s, terminal);
      },
      nb::arg("chain"), nb::arg("constraint"), nb::arg("theta0"), nb::arg("lambda0"), nb::arg("actuator"),
      nb::arg("settings"), nb::arg("terminal") = LaggedTerminalWeights::none(),
      "Designs Theorem 2's regulator for the lagged finger at (theta0, 0, tau0, lambda0) (docs/actuator_lag.md).\n"
      "settings are the chain's (Q, Qf 2n x 2n, x_star, x_ref 2n), padded to z inside; terminal adds the actuator at\n"
      "rest at t_final (LaggedTerminalWeights.at_rest(), as the task). Raises InvalidArgument naming the field\n"
      "(time_constant, delay_steps, terminal.*, the settings'), NumericalError for a rank-deficient constraint.");

  nb::class_<LaggedControllerX>(m, "LaggedConstrainedLqController",
                                "The real-time law of the lagged design: u = u0 - Kx_k V2^T (z - z0) - feedforward_k "
                                "at the full state z = (theta, thetadot, tau) (3n); k >= N uses the steady-state law "
                                "if the DARE converged, else the last step's.")
      .def(nb::init<const LaggedDesignX&>(), nb::arg("design"))
      .def_prop_ro("horizon", &LaggedControllerX::horizon)
      .def_prop_ro("uses_steady_state", &LaggedControllerX::uses_steady_state)
      .def_prop_ro("x0", [](const LaggedControllerX& c) { return VecX(c.x0()); })
      .def_prop_ro("u0", [](const LaggedControllerX& c) { return VecX(c.u0()); })
      .def_prop_ro("lambda0", [](const LaggedControllerX& c) { return VecX(c.lambda0()); })
      .def(
          "compute",
          [](const LaggedControllerX& c, const VecX& z, int k) {
            check_vector(z, c.x0().size(), "LaggedConstrainedLqController.compute", "z");
            return VecX(c.compute(z, k));
          },
          nb::arg("z"), nb::arg("k"), "u [N m] (n,) at full state z (3n,) and step k")
      .def(
          "predicted_lambda",
          [](const LaggedControllerX& c, const VecX& z, const VecX& u) {
            check_vector(z, c.x0().size(), "LaggedConstrainedLqController.predicted_lambda", "z");
            check_vector(u, c.u0().size(), "LaggedConstrainedLqController.predicted_lambda", "u");
            return VecX(c.predicted_lambda(z, u));
          },
          nb::arg("z"), nb::arg("u"), "eq. 22 [N] (m,)")
      .def(
          "gain", [](const LaggedControllerX& c, int k) { return MatX(c.gain(k)); }, nb::arg("k"),
          "Kx_k V2^T (n, 3n)")
      .def(
          "feedforward", [](const LaggedControllerX& c, int k) { return VecX(c.feedforward(k)); }, nb::arg("k"))
      .def("__repr__", [](const LaggedControllerX& c) {
        return Repr("LaggedConstrainedLqController")("horizon", c.horizon())("uses_steady_state",
                                                                              c.uses_steady_state())("x0", VecX(c.x0()))
            .str();
      });
}

}  // namespace finger_lq::python
