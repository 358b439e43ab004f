// Binds the contact-constrained LQ regulator (Theorem 2) for run-time n and m: the linearisation
// (eqs. 19-20), relative degrees (Definitions 1-2), the realisation (eqs. 21-22), the reduced cost (eq. 23),
// the Riccati sweep (eqs. 25-31), the steady state, the design and the real-time controller. Every
// intermediate matrix is a read-only property. Marshalling only: sizes are checked here, numerics live in C++.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bindings.hpp"
#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/constrained_lq_rollout.hpp"
#include "finger_lq/control/delayed_loop.hpp"
#include "native_policy.hpp"
#include "repr.hpp"

namespace finger_lq::python {

namespace {
using ChainX = Chain<Dynamic>;
using ConstraintX = Constraint<Dynamic>;
using LinX = DaeLinearisation<Dynamic, Dynamic>;
using DesignX = ConstrainedLqDesign<Dynamic, Dynamic>;
using Design3 = ConstrainedLqDesign<3, 1>;

template <class V>
std::vector<V> copy_vector(const std::vector<V>& v) {
  return v;
}

// A linearisation of one engine as the other's (a copy of every field; sizes already consistent).
template <int N2, int M2, int N1, int M1>
DaeLinearisation<N2, M2> resized(const DaeLinearisation<N1, M1>& a) {
  DaeLinearisation<N2, M2> b;
  b.theta_given = a.theta_given;
  b.phi_given = a.phi_given;
  b.projection = a.projection;
  b.projected = a.projected;
  b.projection_converged = a.projection_converged;
  b.projection_iterations = a.projection_iterations;
  b.x0 = a.x0;
  b.phi = a.phi;
  b.lambda0 = a.lambda0;
  b.u0 = a.u0;
  b.J_Phi = a.J_Phi;
  b.jacobian_rank = a.jacobian_rank;
  b.dt = a.dt;
  b.F_x = a.F_x;
  b.F_u = a.F_u;
  b.F_lambda = a.F_lambda;
  b.A = a.A;
  b.B = a.B;
  b.C = a.C;
  b.D = a.D;
  return b;
}

// A design of one engine as the other's: only the linearisation has fixed sizes, the rest is run-time-sized.
template <int N2, int M2, int N1, int M1>
ConstrainedLqDesign<N2, M2> resized(const ConstrainedLqDesign<N1, M1>& a) {
  ConstrainedLqDesign<N2, M2> b;
  b.settings = a.settings;
  b.linearisation = resized<N2, M2>(a.linearisation);
  b.realisation = a.realisation;
  b.cost = a.cost;
  b.riccati = a.riccati;
  b.steady_state = a.steady_state;
  b.continuous = a.continuous;
  b.loop = a.loop;
  return b;
}

// The fixed-size engine (n = 3 on one constraint, compiled into the library) serves these sizes.
bool fixed_size_contact(const ChainX& c, const ConstraintX& k) { return c.dof() == 3 && k.count() == 1; }
}  // namespace

void bind_constrained_lq(nb::module_& m) {
  nb::enum_<EquilibriumProjection>(m, "EquilibriumProjection", "What to do with a given equilibrium posture theta0.")
      .value("NONE", EquilibriumProjection::None, "linearise at theta0 as given")
      .value("GAUSS_NEWTON", EquilibriumProjection::GaussNewton, "move theta0 onto Phi = 0 first (minimum-norm steps)");

  nb::class_<LinearisationSettings>(m, "LinearisationSettings", "Settings of the DAE linearisation (eqs. 19-20).")
      .def(nb::init<>())
      .def_rw("dt", &LinearisationSettings::dt, "time step [s]")
      .def_rw("projection", &LinearisationSettings::projection, "EquilibriumProjection")
      .def_rw("projection_tolerance", &LinearisationSettings::projection_tolerance,
              "Gauss-Newton stops at max |Phi| <= this [m]")
      .def_rw("projection_max_iterations", &LinearisationSettings::projection_max_iterations)
      .def_rw("rank_tolerance", &LinearisationSettings::rank_tolerance, "relative rank test of J_Phi")
      .def("validate", &LinearisationSettings::validate)
      .def("__repr__", [](const LinearisationSettings& s) {
        return Repr("LinearisationSettings")("dt", s.dt)("projection", to_string(s.projection))("rank_tolerance",
                                                                                                s.rank_tolerance)
            .str();
      });

  nb::class_<RealisationSettings>(m, "RealisationSettings", "Rank and zero tolerances of the realisation (eqs. 21-22).")
      .def(nb::init<>())
      .def_rw("rank_tolerance", &RealisationSettings::rank_tolerance,
              "singular values of Gamma below this * s_max are zero")
      .def_rw("zero_tolerance", &RealisationSettings::zero_tolerance, "relative zero test of Definitions 1-2")
      .def("validate", &RealisationSettings::validate)
      .def("__repr__", [](const RealisationSettings& s) {
        return Repr("RealisationSettings")("rank_tolerance", s.rank_tolerance)("zero_tolerance", s.zero_tolerance)
            .str();
      });

  nb::class_<ConstrainedLqSettings>(
      m, "ConstrainedLqSettings",
      "Design settings of the constrained LQ regulator (Theorem 2). Empty references mean "
      "the paper's cost (zero); empty x_star means x0.")
      .def(nb::init<>())
      .def_rw("linearisation", &ConstrainedLqSettings::linearisation)
      .def_rw("realisation", &ConstrainedLqSettings::realisation)
      .def_rw("horizon", &ConstrainedLqSettings::horizon, "N steps")
      .def_rw("Q", &ConstrainedLqSettings::Q, "stage state weight (2n, 2n), PSD")
      .def_rw("Qf", &ConstrainedLqSettings::Qf, "terminal state weight (2n, 2n), PSD")
      .def_rw("P", &ConstrainedLqSettings::P, "multiplier weight (m, m), PSD")
      .def_rw("R", &ConstrainedLqSettings::R, "control weight (n, n), positive definite")
      .def_rw("x_star", &ConstrainedLqSettings::x_star, "terminal target (2n,); empty: x0")
      .def_rw("x_ref", &ConstrainedLqSettings::x_ref, "stage state reference (2n,); empty: 0")
      .def_rw("lambda_ref", &ConstrainedLqSettings::lambda_ref, "multiplier reference [N] (m,); empty: 0")
      .def_rw("u_ref", &ConstrainedLqSettings::u_ref, "control reference [N m] (n,); empty: 0")
      .def_rw("u_ref_at_equilibrium", &ConstrainedLqSettings::u_ref_at_equilibrium,
              "weight u - u0 (u0 = J_Phi^T lambda0, computed in the design; u_ref must be empty) instead of u - u_ref")
      .def_rw("discretisation", &ConstrainedLqSettings::discretisation,
              "the reduced model of eq. 21: Discretisation.euler (the paper's) or Discretisation.zoh")
      .def_rw("steady_state", &ConstrainedLqSettings::steady_state, "also solve the reduced DARE")
      .def_rw("dare_max_iterations", &ConstrainedLqSettings::dare_max_iterations)
      .def_rw("dare_tolerance", &ConstrainedLqSettings::dare_tolerance)
      .def_static("paper", &ConstrainedLqSettings::paper, nb::arg("n") = 3, nb::arg("m") = 1, nb::arg("dt") = 1e-3,
                  nb::arg("horizon") = 100, "The paper's weights (eq. 54): Q = 0, Qf = I, P = dt 1e-3, R = dt 1e-4.")
      .def("validate", &ConstrainedLqSettings::validate, nb::arg("n"), nb::arg("m"))
      .def("__repr__", [](const ConstrainedLqSettings& s) {
        return Repr("ConstrainedLqSettings")("horizon", s.horizon)("dt", s.linearisation.dt)
            .shape("Q", s.Q)
            .shape("Qf", s.Qf)
            .shape("P", s.P)
            .shape("R", s.R)("steady_state", s.steady_state)
            .str();
      });

  nb::class_<LinX>(m, "DaeLinearisation", "The linearised DAE (eqs. 19-20) and the equilibrium it was taken at.")
      .def_ro("theta_given", &LinX::theta_given, "theta0 as given [rad] (n,)")
      .def_ro("phi_given", &LinX::phi_given, "Phi at theta_given [m] (m,)")
      .def_ro("projection", &LinX::projection)
      .def_ro("projected", &LinX::projected, "True if theta0 was moved onto the constraint")
      .def_ro("projection_converged", &LinX::projection_converged)
      .def_ro("projection_iterations", &LinX::projection_iterations)
      .def_ro("x0", &LinX::x0, "equilibrium state used (2n,)")
      .def_ro("phi", &LinX::phi, "Phi at the theta0 used [m] (m,)")
      .def_ro("lambda0", &LinX::lambda0, "[N] (m,)")
      .def_ro("u0", &LinX::u0, "equilibrium torque [N m] (n,)")
      .def_ro("J_Phi", &LinX::J_Phi, "dPhi/dp J (m, n)")
      .def_ro("jacobian_rank", &LinX::jacobian_rank)
      .def_ro("dt", &LinX::dt)
      .def_ro("A", &LinX::A, "I + dt dF/dx (2n, 2n)")
      .def_ro("B", &LinX::B, "dt dF/du (2n, n)")
      .def_ro("C", &LinX::C, "dt dF/dlambda (2n, m)")
      .def_ro("D", &LinX::D, "dt [J_Phi, 0] (m, 2n)")
      .def("__repr__", [](const LinX& l) {
        return Repr("DaeLinearisation")("x0", l.x0)("lambda0", l.lambda0)("u0", l.u0)("jacobian_rank", l.jacobian_rank)(
                   "projected", l.projected)("dt", l.dt)
            .str();
      });

  m.def(
      "linearise_dae",
      [](const ChainX& c, const ConstraintX& k, const VecX& theta0, const VecX& lambda0,
         const LinearisationSettings& s) {
        check_vector(theta0, c.dof(), "linearise_dae", "theta0");
        check_vector(lambda0, k.count(), "linearise_dae", "lambda0");
        return linearise_dae(c, k, theta0, lambda0, s);
      },
      nb::arg("chain"), nb::arg("constraint"), nb::arg("theta0"), nb::arg("lambda0"),
      nb::arg("settings") = LinearisationSettings(),
      "Linearises the constrained DAE at (theta0, 0, lambda0) (eqs. 19-20).");

  m.def(
      "project_onto_constraint",
      [](const ChainX& c, const ConstraintX& k, const VecX& theta, Scalar tol, int max_it) {
        check_vector(theta, c.dof(), "project_onto_constraint", "theta");
        const auto r = project_onto_constraint(c, k, theta, tol, max_it);
        return std::make_tuple(VecX(r.theta), r.iterations, r.converged);
      },
      nb::arg("chain"), nb::arg("constraint"), nb::arg("theta"), nb::arg("tolerance") = 1e-13,
      nb::arg("max_iterations") = 50, "Minimum-norm Gauss-Newton onto Phi = 0: (theta, iterations, converged).");

  nb::class_<RelativeDegrees>(m, "RelativeDegrees", "r_i and sigma_i (Definitions 1-2).")
      .def_ro("r", &RelativeDegrees::r)
      .def_ro("sigma", &RelativeDegrees::sigma)
      .def("sigma_sum", &RelativeDegrees::sigma_sum)
      .def("__repr__",
           [](const RelativeDegrees& d) { return Repr("RelativeDegrees")("r", d.r)("sigma", d.sigma).str(); });
  m.attr("INFINITE_RELATIVE_DEGREE") = kInfiniteRelativeDegree;
  m.def("relative_degrees", &relative_degrees, nb::arg("A"), nb::arg("B"), nb::arg("C"), nb::arg("D"),
        nb::arg("zero_tolerance") = 1e-10,
        "Relative degrees of the linearised DAE; finger_lq.InvalidArgument (a ValueError) if sigma_i > r_i.");

  nb::class_<DaeRealisation>(m, "DaeRealisation", "Every matrix of the realisation (eqs. 21-22).")
      .def_ro("degrees", &DaeRealisation::degrees)
      .def_ro("reduced_dim", &DaeRealisation::reduced_dim)
      .def_ro("Gamma", &DaeRealisation::Gamma)
      .def_ro("U", &DaeRealisation::U)
      .def_ro("singular_values", &DaeRealisation::singular_values)
      .def_ro("V1", &DaeRealisation::V1)
      .def_ro("V2", &DaeRealisation::V2)
      .def_ro("T", &DaeRealisation::T)
      .def_ro("Tinv", &DaeRealisation::Tinv)
      .def_ro("W1", &DaeRealisation::W1)
      .def_ro("W2", &DaeRealisation::W2)
      .def_ro("T_condition", &DaeRealisation::T_condition)
      .def_ro("T_equilibrated_condition", &DaeRealisation::T_equilibrated_condition)
      .def_ro("G", &DaeRealisation::G)
      .def_ro("H", &DaeRealisation::H)
      .def_ro("L", &DaeRealisation::L)
      .def_ro("Abar", &DaeRealisation::Abar)
      .def_ro("Bbar", &DaeRealisation::Bbar)
      .def_ro("Dbar", &DaeRealisation::Dbar)
      .def_ro("Ebar", &DaeRealisation::Ebar)
      .def("__repr__", [](const DaeRealisation& r) {
        return Repr("DaeRealisation")("sigma", r.degrees.sigma)("reduced_dim", r.reduced_dim)(
                   "T_equilibrated_condition", r.T_equilibrated_condition)
            .str();
      });
  m.def("delayed_loop_matrix", &delayed_loop_matrix, nb::arg("A"), nb::arg("B"), nb::arg("Kx"), nb::arg("delay_steps"),
        "The loop xbar+ = A xbar + B u_{k-d}, u_k = -Kx xbar_k as z+ = Z z with z = (xbar, u_{k-1}, ..., u_{k-d}).");
  m.def("delayed_loop_spectral_radius", &delayed_loop_spectral_radius, nb::arg("A"), nb::arg("B"), nb::arg("Kx"),
        nb::arg("delay_steps"), "rho(delayed_loop_matrix(...)): < 1 iff the delayed loop is stable.");
  m.def("realise_dae", &realise_dae, nb::arg("A"), nb::arg("B"), nb::arg("C"), nb::arg("D"),
        nb::arg("settings") = RealisationSettings(), "The realisation (eqs. 21-22) of (A, B, C, D).");

  nb::class_<ReducedCost>(m, "ReducedCost", "The cost in reduced coordinates (eq. 23) and eq. 30.")
      .def_ro("ubar0", &ReducedCost::ubar0)
      .def_ro("xbar0", &ReducedCost::xbar0)
      .def_ro("Qbar", &ReducedCost::Qbar)
      .def_ro("Pbar", &ReducedCost::Pbar)
      .def_ro("Rbar", &ReducedCost::Rbar)
      .def_ro("Qbar_f", &ReducedCost::Qbar_f)
      .def_ro("v_N", &ReducedCost::v_N)
      .def_ro("calA", &ReducedCost::calA)
      .def_ro("calQ", &ReducedCost::calQ)
      .def_ro("Rbar_inv_PbarT", &ReducedCost::Rbar_inv_PbarT)
      .def_ro("stage_constant", &ReducedCost::stage_constant)
      .def_ro("terminal_constant", &ReducedCost::terminal_constant)
      .def_ro("x_star", &ReducedCost::x_star)
      .def("__repr__", [](const ReducedCost& c) {
        return Repr("ReducedCost")
            .shape("Qbar", c.Qbar)
            .shape("Pbar", c.Pbar)
            .shape("Rbar", c.Rbar)("terminal_constant", c.terminal_constant)
            .str();
      });

  nb::class_<RiccatiSequence>(m, "RiccatiSequence", "The backward sweep of Theorem 2 (eqs. 25-31); lists indexed by k.")
      .def_prop_ro("S", [](const RiccatiSequence& r) { return copy_vector(r.S); })
      .def_prop_ro("v", [](const RiccatiSequence& r) { return copy_vector(r.v); })
      .def_prop_ro("c", [](const RiccatiSequence& r) { return copy_vector(r.c); })
      .def_prop_ro("K", [](const RiccatiSequence& r) { return copy_vector(r.K); })
      .def_prop_ro("Kv", [](const RiccatiSequence& r) { return copy_vector(r.Kv); })
      .def_prop_ro("Ku", [](const RiccatiSequence& r) { return copy_vector(r.Ku); })
      .def_prop_ro("Kx", [](const RiccatiSequence& r) { return copy_vector(r.Kx); })
      .def_prop_ro("feedforward", [](const RiccatiSequence& r) { return copy_vector(r.feedforward); })
      .def("__repr__", [](const RiccatiSequence& r) {
        Repr out("RiccatiSequence");
        out("horizon", r.K.size());
        if (!r.S.empty()) out.shape("S_0", r.S.front());
        return out.str();
      });

  nb::enum_<SteadyStateStatus>(m, "SteadyStateStatus")
      .value("NOT_COMPUTED", SteadyStateStatus::NotComputed)
      .value("CONVERGED", SteadyStateStatus::Converged)
      .value("NOT_CONVERGED", SteadyStateStatus::NotConverged)
      .value("NOT_STABILISING", SteadyStateStatus::NotStabilising);

  nb::class_<SteadyStateLq>(m, "SteadyStateLq", "The reduced DARE's solution and steady-state law.")
      .def_ro("status", &SteadyStateLq::status)
      .def_ro("iterations", &SteadyStateLq::iterations)
      .def_ro("S", &SteadyStateLq::S)
      .def_ro("K", &SteadyStateLq::K)
      .def_ro("Kx", &SteadyStateLq::Kx)
      .def_ro("v", &SteadyStateLq::v)
      .def_ro("feedforward", &SteadyStateLq::feedforward)
      .def_ro("spectral_radius", &SteadyStateLq::spectral_radius)
      .def("__repr__", [](const SteadyStateLq& s) {
        return Repr("SteadyStateLq")("status", to_string(s.status))("iterations", s.iterations)("spectral_radius",
                                                                                                s.spectral_radius)
            .str();
      });

  nb::class_<ConstrainedLqRollout>(m, "ConstrainedLqRollout",
                                   "Theorem 2's predicted trajectory on its linear model (ConstrainedLqDesign.rollout); "
                                   "rows are steps k.")
      .def_ro("x", &ConstrainedLqRollout::x, "x_k = x0 + W2 xbar_k, k = 0..N (N + 1, 2n)")
      .def_ro("xbar", &ConstrainedLqRollout::xbar, "reduced states xbar_k, k = 0..N (N + 1, nr)")
      .def_ro("lambda_", &ConstrainedLqRollout::lambda, "multipliers of eq. 22 [N], k = 0..N-1 (N, m)")
      .def_ro("u", &ConstrainedLqRollout::u, "controls u0 + delta u_k (eq. 24) [N m], k = 0..N-1 (N, n)")
      .def_ro("cost", &ConstrainedLqRollout::cost, "the design's trajectory_cost of it (= predicted_cost)")
      .def("__repr__", [](const ConstrainedLqRollout& r) {
        return Repr("ConstrainedLqRollout")("steps", r.u.rows())("cost", r.cost).str();
      });

  nb::class_<DesignX>(m, "ConstrainedLqDesign", "The whole design of Theorem 2.")
      .def_ro("settings", &DesignX::settings)
      .def_ro("linearisation", &DesignX::linearisation)
      .def_ro("realisation", &DesignX::realisation)
      .def_ro("cost", &DesignX::cost)
      .def_ro("riccati", &DesignX::riccati)
      .def_ro("steady_state", &DesignX::steady_state)
      .def_prop_ro("horizon", &DesignX::horizon)
      .def_prop_ro("reduced_dim", &DesignX::reduced_dim)
      .def("reduced_state", &DesignX::reduced_state, nb::arg("x"), "xbar = V2^T (x - x0)")
      .def("control", &DesignX::control, nb::arg("x"), nb::arg("k"), "u0 + delta u_k (eq. 24)")
      .def("predicted_lambda", &DesignX::predicted_lambda, nb::arg("x"), nb::arg("u"), "eq. 22")
      .def("predicted_cost", &DesignX::predicted_cost, nb::arg("x"), "optimal cost from x at k = 0")
      .def("full_state_gain", &DesignX::full_state_gain, nb::arg("k"), "Kx_k V2^T (n, 2n)")
      .def_prop_ro(
          "loop_spectral_radius", [](const DesignX& d) { return d.loop.spectral_radius; },
          "rho(A_zoh - B_zoh Kx_0): the designed loop on the exact model (< 1 stable; the design-time check)")
      .def(
          "delayed_loop_spectral_radius",
          [](const DesignX& d, int delay_steps) {
            return delayed_loop_spectral_radius(d.continuous.exact.A, d.continuous.exact.B, d.riccati.Kx[0],
                                                delay_steps);
          },
          nb::arg("delay_steps"),
          "rho of the designed loop (Kx_0 on the exact model) when the command acts delay_steps control periods "
          "late (control/delayed_loop.hpp); delay_steps = 0 gives loop_spectral_radius")
      .def(
          "delay_margin_steps",
          [](const DesignX& d, int max_delay_steps) {
            return delay_margin_steps(d.continuous.exact.A, d.continuous.exact.B, d.riccati.Kx[0], max_delay_steps);
          },
          nb::arg("max_delay_steps") = 100,
          "The largest command delay in control periods (scanned up to max_delay_steps) for which the designed "
          "loop stays stable at every delay up to it; -1 if unstable without delay")
      .def(
          "rollout", [](const DesignX& d, const VecX& x_start) { return rollout(d, x_start); }, nb::arg("x_start"),
          "Theorem 2's predicted trajectory from the full state x_start (2n,) on the linear model the design was made\n"
          "on (eqs. 21, 22, 24): a ConstrainedLqRollout with x (N + 1, 2n), lambda_ (N, m), u (N, n) and its cost.\n"
          "x_start is projected onto the constraint manifold (xbar_0 = V2^T (x_start - x0)).")
      .def(
          "trajectory_cost",
          [](const DesignX& d, const MatX& x, const MatX& lambda, const MatX& u) {
            return trajectory_cost(d, x, lambda, u);
          },
          nb::arg("x"), nb::arg("lambda_"), nb::arg("u"),
          "The design's cost (eq. 18 discretised, with its references) of any trajectory: x (N + 1, 2n), lambda_ (N, m),\n"
          "u (N, n). Raises InvalidArgument naming the argument whose shape is wrong. (`cost` is the reduced cost\n"
          "of eq. 23, a ReducedCost.)")
      .def("__repr__", [](const DesignX& d) {
        return Repr("ConstrainedLqDesign")("horizon", d.horizon())("reduced_dim", d.reduced_dim())(
                   "x0", d.linearisation.x0)("lambda0", d.linearisation.lambda0)("steady_state",
                                                                                 to_string(d.steady_state.status))
            .str();
      });

  m.def(
      "design_constrained_lq",
      [](const ChainX& c, const ConstraintX& k, const VecX& theta0, const VecX& lambda0,
         const ConstrainedLqSettings& s, const std::string& engine) {
        const bool fixed = wants_fixed_engine(engine, "design_constrained_lq") && fixed_size_contact(c, k);
        check_vector(theta0, c.dof(), "design_constrained_lq", "theta0");
        check_vector(lambda0, k.count(), "design_constrained_lq", "lambda0");
        nb::gil_scoped_release release;
        if (fixed)
          return resized<Dynamic, Dynamic>(design_constrained_lq(Chain<3>(c.params()),
                                                                 Constraint<1>(k.jacobian(), k.offset()),
                                                                 Vec<3>(theta0), Vec<1>(lambda0), s));
        return design_constrained_lq(c, k, theta0, lambda0, s);
      },
      nb::arg("chain"), nb::arg("constraint"), nb::arg("theta0"), nb::arg("lambda0"), nb::arg("settings"),
      nb::arg("engine") = "auto",
      "Designs the regulator of Theorem 2 at (theta0, 0, lambda0).\n"
      "engine: 'auto' (the fixed-size engine for a 3-link chain on one constraint, the run-time-sized one otherwise)\n"
      "or 'dynamic' (the run-time-sized one always: for comparisons); the result is the same class either way.");

  nb::class_<NativeContactController>(
      m, "ConstrainedLqController",
      "The real-time law u = u0 - Kx_k V2^T (x - x0) - feedforward_k (eq. 24); k >= N uses the steady-state law if "
      "the DARE converged, else the last step's. A native policy: simulate() runs it in C++, with no Python call "
      "per step (on the fixed-size engine for n = 3 on one surface); calling it, controller(x, t, k), gives "
      "compute(x, k).")
      .def(
          "__init__",
          [](NativeContactController* p, const DesignX& d, const std::string& engine) {
            const bool fixed = wants_fixed_engine(engine, "ConstrainedLqController") &&
                               d.linearisation.u0.size() == 3 && d.linearisation.lambda0.size() == 1;
            NativeContactController law;  // built first: a throwing constructor leaves *p unconstructed
            if (fixed)
              law.fixed.emplace(resized<3, 1>(d));
            else
              law.dynamic.emplace(d);
            new (p) NativeContactController(std::move(law));
          },
          nb::arg("design"), nb::arg("engine") = "auto",
          "engine: 'auto' (the fixed-size law for n = 3 on one constraint, the run-time-sized one otherwise) or\n"
          "'dynamic' (the run-time-sized one always: for comparisons).")
      .def_prop_ro("horizon",
                   [](const NativeContactController& c) { return c.visit([](const auto& l) { return l.horizon(); }); })
      .def_prop_ro("uses_steady_state",
                   [](const NativeContactController& c) {
                     return c.visit([](const auto& l) { return l.uses_steady_state(); });
                   })
      .def_prop_ro(
          "uses_fixed_size", [](const NativeContactController& c) { return c.fixed.has_value(); },
          "True when the fixed-size law (n = 3, m = 1, compiled into the library) is held.")
      .def("__repr__",
           [](const NativeContactController& c) {
             return c.visit([](const auto& l) {
               return Repr("ConstrainedLqController")("horizon", l.horizon())("uses_steady_state",
                                                                              l.uses_steady_state())("x0", VecX(l.x0()))
                   .str();
             });
           })
      .def_prop_ro("x0",
                   [](const NativeContactController& c) { return c.visit([](const auto& l) { return VecX(l.x0()); }); })
      .def_prop_ro("u0",
                   [](const NativeContactController& c) { return c.visit([](const auto& l) { return VecX(l.u0()); }); })
      .def_prop_ro("lambda0", [](const NativeContactController& c) {
        return c.visit([](const auto& l) { return VecX(l.lambda0()); });
      })
      .def(
          "compute",
          [](const NativeContactController& c, const VecX& x, int k) {
            return c.visit([&](const auto& l) {
              check_vector(x, l.x0().size(), "ConstrainedLqController.compute", "x");
              return VecX(l.compute(x, k));
            });
          },
          nb::arg("x"), nb::arg("k"), "u [N m] (n,) at full state x (2n,) and step k")
      .def(
          "__call__",
          [](const NativeContactController& c, const VecX& x, double, int k) {
            return c.visit([&](const auto& l) {
              check_vector(x, l.x0().size(), "ConstrainedLqController", "x");
              return VecX(l.compute(x, k));
            });
          },
          nb::arg("x"), nb::arg("t"), nb::arg("k"), "The policy protocol of simulate(): compute(x, k).")
      .def(
          "predicted_lambda",
          [](const NativeContactController& c, const VecX& x, const VecX& u) {
            return c.visit([&](const auto& l) {
              check_vector(x, l.x0().size(), "ConstrainedLqController.predicted_lambda", "x");
              check_vector(u, l.u0().size(), "ConstrainedLqController.predicted_lambda", "u");
              return VecX(l.predicted_lambda(x, u));
            });
          },
          nb::arg("x"), nb::arg("u"), "eq. 22 [N] (m,)")
      .def(
          "gain",
          [](const NativeContactController& c, int k) {
            return c.visit([&](const auto& l) { return MatX(l.gain(k)); });
          },
          nb::arg("k"), "Kx_k V2^T (n, 2n)")
      .def(
          "feedforward",
          [](const NativeContactController& c, int k) {
            return c.visit([&](const auto& l) { return VecX(l.feedforward(k)); });
          },
          nb::arg("k"));
}

}  // namespace finger_lq::python
