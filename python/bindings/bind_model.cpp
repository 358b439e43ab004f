// Binds the chain model (ChainParams, Chain, Constraint, the dynamics functions) for run-time
// n and m. Inputs are checked here (sizes, finiteness) so bad numpy input is a ValueError.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include "bindings.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/numdiff.hpp"
#include "repr.hpp"

namespace finger_lq::python {

using ChainX = Chain<Dynamic>;
using ConstraintX = Constraint<Dynamic>;

namespace {
void check_state(const ChainX& c, const VecX& x, const VecX& u, const char* where) {
  check_vector(x, 2 * c.dof(), where, "x");
  check_vector(u, c.dof(), where, "u");
}

//! lengths and masses; com_offsets and inertias where they are not the point masses', gravity where not 0.
std::string repr(const ChainParams& p) {
  Repr r("ChainParams");
  r("lengths", p.lengths)("masses", p.masses);
  const bool point = p.com_offsets.size() == p.lengths.size() && p.com_offsets == p.lengths &&
                     p.inertias.size() == p.lengths.size() && p.inertias.isZero(0);
  if (!point) r("com_offsets", p.com_offsets)("inertias", p.inertias);
  if (!p.gravity.isZero(0)) r("gravity", p.gravity);
  return r.str();
}
}  // namespace

void bind_model(nb::module_& m) {
  nb::class_<ChainParams>(
      m, "ChainParams",
      "Physical parameters of an n-link planar chain (SI units). Link i's centre of mass lies "
      "com_offsets[i] from its proximal joint; the paper's point masses have com_offsets = lengths.")
      .def(nb::init<>())
      .def_rw("lengths", &ChainParams::lengths, "link lengths [m] (n,)")
      .def_rw("masses", &ChainParams::masses, "link masses [kg] (n,)")
      .def_rw("com_offsets", &ChainParams::com_offsets, "centre-of-mass distance from the proximal joint [m] (n,)")
      .def_rw("inertias", &ChainParams::inertias, "rotational inertia about the centre of mass [kg m^2] (n,)")
      .def_rw("gravity", &ChainParams::gravity, "gravity in the plane [m/s^2] (2,); the paper: zero")
      .def_prop_ro("dof", &ChainParams::dof, "number of links n")
      .def_static("paper", &ChainParams::paper,
                  "The paper's index finger: l = (0.06, 0.06, 0.05) m, m = (0.05, 0.05, 0.03) kg.")
      .def_static("uniform", &ChainParams::uniform, nb::arg("n"), nb::arg("total_length") = 0.17,
                  nb::arg("total_mass") = 0.13, "A uniform n-link chain of point masses.")
      .def_static("point_masses", &ChainParams::point_masses, nb::arg("lengths"), nb::arg("masses"),
                  nb::arg("gravity") = Vec2::Zero().eval(), "Point masses at the distal ends (the paper's model).")
      .def("validate", &ChainParams::validate,
           "Raises finger_lq.InvalidArgument (a ValueError) naming the field (its .field) if a size, sign or value is "
           "wrong.")
      .def("__repr__", [](const ChainParams& p) { return repr(p); });

  nb::class_<ChainX>(m, "Chain", "A planar serial chain of revolute joints: kinematics and dynamics (eqs. 1-2, 40-51).")
      .def(nb::init<const ChainParams&>(), nb::arg("params") = ChainParams::paper())
      .def_prop_ro("dof", &ChainX::dof, "number of joints n")
      .def_prop_ro("params", &ChainX::params)
      .def("__repr__", [](const ChainX& c) { return "Chain(" + repr(c.params()) + ")"; })
      .def(
          "fingertip",
          [](const ChainX& c, const VecX& q) {
            check_vector(q, c.dof(), "Chain.fingertip", "theta");
            return finite_result(on_paper_size(c,
                                               [&](const auto& ch) {
                                                 using V = typename std::decay_t<decltype(ch)>::VecN;
                                                 return Vec2(ch.fingertip(V(q)));
                                               }),
                                 "Chain.fingertip");
          },
          nb::arg("theta"), "Fingertip position p = H(theta) [m] (2,).")
      .def(
          "joint_positions",
          [](const ChainX& c, const VecX& q) {
            check_vector(q, c.dof(), "Chain.joint_positions", "theta");
            return finite_result(MatX(c.joint_positions(q)), "Chain.joint_positions");
          },
          nb::arg("theta"), "Base, joints and fingertip [m] (2, n+1).")
      .def(
          "jacobian",
          [](const ChainX& c, const VecX& q) {
            check_vector(q, c.dof(), "Chain.jacobian", "theta");
            return finite_result(on_paper_size(c,
                                               [&](const auto& ch) {
                                                 using V = typename std::decay_t<decltype(ch)>::VecN;
                                                 return MatX(ch.jacobian(V(q)));
                                               }),
                                 "Chain.jacobian");
          },
          nb::arg("theta"), "J = dH/dtheta (eq. 2) [m/rad] (2, n).")
      .def(
          "jacobian_dot_times_velocity",
          [](const ChainX& c, const VecX& q, const VecX& qd) {
            check_vector(q, c.dof(), "Chain.jacobian_dot_times_velocity", "theta");
            check_vector(qd, c.dof(), "Chain.jacobian_dot_times_velocity", "thetadot");
            return finite_result(Vec2(c.jacobian_dot_times_velocity(q, qd)), "Chain.jacobian_dot_times_velocity");
          },
          nb::arg("theta"), nb::arg("thetadot"), "Jdot thetadot [m/s^2] (2,).")
      .def(
          "mass_matrix",
          [](const ChainX& c, const VecX& q) {
            check_vector(q, c.dof(), "Chain.mass_matrix", "theta");
            return finite_result(on_paper_size(c,
                                               [&](const auto& ch) {
                                                 using V = typename std::decay_t<decltype(ch)>::VecN;
                                                 return MatX(ch.mass_matrix(V(q)));
                                               }),
                                 "Chain.mass_matrix");
          },
          nb::arg("theta"), "M(theta) [kg m^2] (n, n), eqs. 40-45 for the paper.")
      .def(
          "coriolis",
          [](const ChainX& c, const VecX& q, const VecX& qd) {
            check_vector(q, c.dof(), "Chain.coriolis", "theta");
            check_vector(qd, c.dof(), "Chain.coriolis", "thetadot");
            return finite_result(on_paper_size(c,
                                               [&](const auto& ch) {
                                                 using V = typename std::decay_t<decltype(ch)>::VecN;
                                                 return VecX(ch.coriolis(V(q), V(qd)));
                                               }),
                                 "Chain.coriolis");
          },
          nb::arg("theta"), nb::arg("thetadot"), "C(theta, thetadot) [N m] (n,), eqs. 46-48 for the paper.")
      .def(
          "gravity",
          [](const ChainX& c, const VecX& q) {
            check_vector(q, c.dof(), "Chain.gravity", "theta");
            return finite_result(VecX(c.gravity(q)), "Chain.gravity");
          },
          nb::arg("theta"), "G(theta) [N m] (n,).")
      .def(
          "nonlinear_effects",
          [](const ChainX& c, const VecX& q, const VecX& qd) {
            check_vector(q, c.dof(), "Chain.nonlinear_effects", "theta");
            check_vector(qd, c.dof(), "Chain.nonlinear_effects", "thetadot");
            return finite_result(VecX(c.nonlinear_effects(q, qd)), "Chain.nonlinear_effects");
          },
          nb::arg("theta"), nb::arg("thetadot"), "C + G [N m] (n,).")
      .def(
          "kinetic_energy",
          [](const ChainX& c, const VecX& q, const VecX& qd) {
            check_vector(q, c.dof(), "Chain.kinetic_energy", "theta");
            check_vector(qd, c.dof(), "Chain.kinetic_energy", "thetadot");
            return c.kinetic_energy(q, qd);
          },
          nb::arg("theta"), nb::arg("thetadot"), "Kinetic energy [J].")
      .def(
          "potential_energy",
          [](const ChainX& c, const VecX& q) {
            check_vector(q, c.dof(), "Chain.potential_energy", "theta");
            return c.potential_energy(q);
          },
          nb::arg("theta"), "Gravitational potential energy [J].");

  nb::class_<ConstraintX>(m, "Constraint", "m affine fingertip constraints Phi(p) = N p - b (eq. 3).")
      .def(nb::init<const MatX&, const VecX&>(), nb::arg("normal"), nb::arg("offset"))
      .def_static("line", &ConstraintX::line, nb::arg("normal"), nb::arg("offset"),
                  "The line n . p = offset (normal normalised); Phi < 0 is the free side.")
      .def_static("pinned", &ConstraintX::pinned, nb::arg("point"), "The fingertip pinned at a point (m = 2).")
      .def_static("paper_surface", &ConstraintX::paper_surface, "The paper's surface x = 0 (eq. 52).")
      .def_prop_ro("count", &ConstraintX::count, "number of constraints m")
      .def("__repr__",
           [](const ConstraintX& c) {
             Repr r("Constraint");
             r("m", c.count());
             for (int i = 0; i < c.count(); ++i)
               r(c.count() == 1 ? "normal" : ("normal" + std::to_string(i)).c_str(), Vec2(c.jacobian().row(i)));
             return r("offset", VecX(c.offset())).str();
           })
      .def(
          "value",
          [](const ConstraintX& c, const Vec2& p) {
            check_vector(p, 2, "Constraint.value", "p");
            return VecX(c.value(p));
          },
          nb::arg("p"), "Phi(p) [m] (m,).")
      .def_prop_ro(
          "jacobian", [](const ConstraintX& c) { return MatX(c.jacobian()); }, "dPhi/dp (m, 2).")
      .def_prop_ro(
          "offset", [](const ConstraintX& c) { return VecX(c.offset()); }, "b [m] (m,).");

  m.def(
      "constraint_jacobian",
      [](const ChainX& c, const ConstraintX& k, const VecX& q) {
        check_vector(q, c.dof(), "constraint_jacobian", "theta");
        return MatX(constraint_jacobian(c, k, q));
      },
      nb::arg("chain"), nb::arg("constraint"), nb::arg("theta"), "J_Phi = dPhi/dp J (m, n).");

  m.def(
      "free_dynamics",
      [](const ChainX& c, const VecX& x, const VecX& u, bool jacobians) {
        check_state(c, x, u, "free_dynamics");
        MatX Fx, Fu;
        nb::gil_scoped_release release;
        VecX xdot = finite_result(on_paper_size(c,
                                                [&](const auto& ch) {
                                                  constexpr int N = std::decay_t<decltype(ch)>::Joints;
                                                  if (!jacobians) return VecX(free_dynamics(ch, x, u));
                                                  Mat<state_dim(N), state_dim(N)> A;
                                                  Mat<state_dim(N), N> B;
                                                  VecX out = free_dynamics(ch, x, u, &A, &B);
                                                  Fx = A;
                                                  Fu = B;
                                                  return out;
                                                }),
                                  "free_dynamics");
        return std::make_tuple(xdot, jacobians ? std::optional<MatX>(Fx) : std::nullopt,
                               jacobians ? std::optional<MatX>(Fu) : std::nullopt);
      },
      nb::arg("chain"), nb::arg("x"), nb::arg("u"), nb::arg("jacobians") = false,
      "xdot = F(x, u) (eq. 6). Returns (xdot (2n,), F_x (2n, 2n) or None, F_u (2n, n) or None).");

  m.def(
      "constrained_dynamics",
      [](const ChainX& c, const ConstraintX& k, const VecX& x, const VecX& u, const VecX& lambda, bool jacobians) {
        check_state(c, x, u, "constrained_dynamics");
        check_vector(lambda, k.count(), "constrained_dynamics", "lambda");
        MatX Fx, Fu, Fl;
        VecX xdot = jacobians ? constrained_dynamics(c, k, x, u, lambda, &Fx, &Fu, &Fl)
                              : constrained_dynamics(c, k, x, u, lambda);
        auto opt = [&](const MatX& A) { return jacobians ? std::optional<MatX>(A) : std::nullopt; };
        return std::make_tuple(xdot, opt(Fx), opt(Fu), opt(Fl));
      },
      nb::arg("chain"), nb::arg("constraint"), nb::arg("x"), nb::arg("u"), nb::arg("lambda_"),
      nb::arg("jacobians") = false,
      "xdot = F(x, u, lambda) (eq. 17). Returns (xdot, F_x, F_u, F_lambda), Jacobians None unless asked.");

  m.def(
      "contact_dynamics",
      [](const ChainX& c, const ConstraintX& k, const VecX& x, const VecX& u) {
        check_state(c, x, u, "contact_dynamics");
        const auto sol = contact_dynamics(c, k, x, u);
        return std::make_tuple(VecX(sol.xdot), VecX(sol.lambda));
      },
      nb::arg("chain"), nb::arg("constraint"), nb::arg("x"), nb::arg("u"),
      "Solves the contact DAE (eqs. 3-5) for (xdot (2n,), lambda (m,)); lambda > 0 presses.");

  m.def(
      "free_dynamics_numdiff",
      [](const ChainX& c, const VecX& x, const VecX& u) {
        check_state(c, x, u, "free_dynamics_numdiff");
        MatX Fx, Fu;
        free_dynamics_numdiff(c, x, u, &Fx, &Fu);
        return std::make_tuple(Fx, Fu);
      },
      nb::arg("chain"), nb::arg("x"), nb::arg("u"), "Central-difference twin of free_dynamics' (F_x, F_u).");
}

}  // namespace finger_lq::python
