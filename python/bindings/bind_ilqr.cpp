// Binds the free-motion iLQR (control/ilqr.hpp) and its feedback policy for run-time n:
// IlqrMode, IlqrStatus, IlqrSettings, QuadraticCost, IlqrIteration, IlqrResult, Ilqr, IlqrPolicy.
// Ilqr also takes the task's free-phase terms (bind_free_terms.cpp): the surface clearance as a
// penalty or as a constraint (the augmented Lagrangian's outer loop), and the landing speed.
// Trajectories cross as numpy arrays: x (N+1, 2n), u (N, n), K (N, n, 2n), k (N, n).
// `Ilqr` runs the fixed-size engine (Ilqr<3>, compiled into the library) for a 3-link chain and the
// run-time-sized one otherwise, chosen at construction: the caller sees one class either way.
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <optional>
#include <type_traits>
#include <utility>

#include "bindings.hpp"
#include "finger_lq/control/clearance_lagrangian.hpp"
#include "finger_lq/control/ilqr.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/control/landing_speed.hpp"
#include "finger_lq/control/surface_clearance.hpp"
#include "native_policy.hpp"
#include "repr.hpp"

namespace finger_lq::python {

namespace {
using ChainX = Chain<Dynamic>;
using SolverX = Ilqr<Dynamic>;
using ResultX = IlqrResult<Dynamic, Dynamic>;
using CostX = QuadraticCost<Dynamic, Dynamic>;

// Rows of a sequence of vectors as a (len, size) matrix.
template <class V>
MatX stack_rows(const std::vector<V>& seq) {
  if (seq.empty()) return MatX(0, 0);
  MatX out(seq.size(), seq[0].size());
  for (std::size_t i = 0; i < seq.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = seq[i].transpose();
  return out;
}

// The gains as a C-ordered (N, nu, nx) numpy array that owns its buffer.
nb::ndarray<nb::numpy, double> stack_gains(const std::vector<MatX>& K) {
  const std::size_t N = K.size(), nu = N ? K[0].rows() : 0, nx = N ? K[0].cols() : 0;
  auto* data = new double[N * nu * nx];
  for (std::size_t k = 0; k < N; ++k)
    for (std::size_t i = 0; i < nu; ++i)
      for (std::size_t j = 0; j < nx; ++j) data[(k * nu + i) * nx + j] = K[k](i, j);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::ndarray<nb::numpy, double>(data, {N, nu, nx}, owner);
}

using Solver3 = Ilqr<3>;
using Result3 = IlqrResult<6, 3>;

// A (N, nu) control matrix as the solver's sequence (of VecU), checked.
template <class VecU>
std::vector<VecU> controls_from(const MatX& u, int N, int nu, const char* where, const char* field = "u_init") {
  if (u.rows() != N || u.cols() != nu)
    throw InvalidArgument(std::string(where) + ": " + field + " must have shape (" + std::to_string(N) + ", " +
                              std::to_string(nu) + "), got (" + std::to_string(u.rows()) + ", " +
                              std::to_string(u.cols()) + ")",
                          field);
  detail::require_finite(u, where, field);
  std::vector<VecU> seq(N);
  for (int k = 0; k < N; ++k) seq[k] = u.row(k).transpose();
  return seq;
}

// The run-time-sized result Python sees, from either engine's (a copy: ~N (nx + nu)(nx + 2) numbers).
ResultX as_dynamic(const ResultX& r) { return r; }
ResultX as_dynamic(const Result3& r) {
  ResultX out;
  out.x.assign(r.x.begin(), r.x.end());
  out.u.assign(r.u.begin(), r.u.end());
  out.K.assign(r.K.begin(), r.K.end());
  out.k.assign(r.k.begin(), r.k.end());
  out.cost_history = r.cost_history;
  out.trace = r.trace;
  out.status = r.status;
  out.mode = r.mode;
  out.iterations = r.iterations;
  out.cost = r.cost;
  out.gradient_norm = r.gradient_norm;
  out.relative_gradient = r.relative_gradient;
  out.dt = r.dt;
  return out;
}

// What the fixed-size FeedbackPolicy reads of a result (x, u, K, dt), from the run-time-sized one Python holds.
Result3 as_fixed(const ResultX& r) {
  Result3 out;
  out.x.assign(r.x.begin(), r.x.end());
  out.u.assign(r.u.begin(), r.u.end());
  out.K.assign(r.K.begin(), r.K.end());
  out.dt = r.dt;
  return out;
}

QuadraticCost<6, 3> as_fixed(const CostX& c) {
  QuadraticCost<6, 3> f;
  f.Q = c.Q;
  f.R = c.R;
  f.Qf = c.Qf;
  f.x_target = c.x_target;
  f.x_ref = c.x_ref;
  f.u_ref = c.u_ref;
  return f;
}

// The surface of a free-phase term: one line (m = 1), as the task's.
Constraint<1> line_surface(const Constraint<Dynamic>& k, const char* where) {
  detail::require(k.count() == 1,
                  std::string(where) + ": surface must be one line (Constraint.line, m = 1), got m = " +
                      std::to_string(k.count()),
                  "surface");
  return Constraint<1>(k.jacobian(), k.offset());
}

// The free-phase terms of one engine (N = 3 or Dynamic), owned beside its solver: the clearance penalty, the
// landing term and their sum; the solver is given the one that is on (as the task's set_free_penalty).
template <int N>
struct FreeTerms {
  static constexpr int NX = state_dim(N);
  std::unique_ptr<SurfaceClearance<N, 1>> clearance;
  std::unique_ptr<LandingSpeed<N, 1>> landing;
  std::unique_ptr<PenaltySum<NX>> both;
  const RunningPenalty<NX>* active() {
    both.reset();
    if (clearance && landing) {
      both = std::make_unique<PenaltySum<NX>>(clearance.get(), landing.get());
      return both.get();
    }
    if (clearance) return clearance.get();
    return landing.get();
  }
};

// A solver bound to Python: the n = 3 engine for a 3-link chain, else the run-time-sized one. Each keeps
// its own copy of the chain (the model holds one). visit() hands the one in use to a generic lambda.
struct PySolver {
  std::unique_ptr<Solver3> fixed;
  std::unique_ptr<SolverX> dynamic;
  ChainParams params;  // for the free-phase terms' own chain
  FreeTerms<3> terms3;
  FreeTerms<Dynamic> termsX;
  template <class Solver>
  auto& terms() {
    if constexpr (std::is_same_v<Solver, Solver3>)
      return terms3;
    else
      return termsX;
  }
  template <class Solver>
  static auto chain_for(const ChainParams& p) {
    if constexpr (std::is_same_v<Solver, Solver3>)
      return Chain<3>(p);
    else
      return ChainX(p);
  }
  PySolver(const ChainX& chain, const CostX& cost, double dt, int horizon, const IlqrSettings& s,
           const std::string& engine)
      : params(chain.params()) {
    detail::require(engine == "auto" || engine == "dynamic",
                    "Ilqr: engine must be 'auto' or 'dynamic', got '" + engine + "'", "engine");
    const Eigen::Index nx = 2 * chain.dof(), nu = chain.dof();
    // The cost's sizes are checked here for both engines: a fixed-size copy of a wrong-sized matrix is not.
    detail::require(cost.Q.rows() == nx && cost.Q.cols() == nx && cost.Qf.rows() == nx && cost.Qf.cols() == nx &&
                        cost.R.rows() == nu && cost.R.cols() == nu && cost.x_target.size() == nx &&
                        cost.x_ref.size() == nx && cost.u_ref.size() == nu,
                    "Ilqr: the cost's sizes must match the chain (Q, Qf " + std::to_string(nx) + " x " +
                        std::to_string(nx) + ", R " + std::to_string(nu) + " x " + std::to_string(nu) +
                        ", x_target, x_ref " + std::to_string(nx) + ", u_ref " + std::to_string(nu) + ")",
                    "cost");
    if (chain.dof() == 3 && engine == "auto")
      fixed = std::make_unique<Solver3>(EulerChainModel<3>(Chain<3>(chain.params())), as_fixed(cost), dt, horizon, s);
    else
      dynamic = std::make_unique<SolverX>(EulerChainModel<Dynamic>(chain), cost, dt, horizon, s);
  }
  template <class F>
  decltype(auto) visit(F&& f) {
    return fixed ? f(*fixed) : f(*dynamic);
  }
  //! Sets one free-phase term of the engine in use: `build(terms, solver, chain, line)` replaces its term (nullptr
  //! when the settings turn it off, after validating them), then the solver is given the sum of those on. A build
  //! that throws leaves the terms and the solver's penalty as they were.
  template <class Settings, class Build>
  void set_free_term(const Constraint<Dynamic>& surface, const Settings& settings, const char* where, Build&& build) {
    visit([&](auto& sv) {
      using Solver = std::decay_t<decltype(sv)>;
      auto& t = terms<Solver>();
      const Constraint<1> line = line_surface(surface, where);
      if (!settings.enabled()) settings.validate(where);
      build(t, sv, chain_for<Solver>(params), line);
      sv.set_running_penalty(t.active());
    });
  }
  template <class F>
  decltype(auto) visit(F&& f) const {
    return fixed ? f(std::as_const(*fixed)) : f(std::as_const(*dynamic));
  }
  bool uses_fixed_size() const { return fixed != nullptr; }
};
}  // namespace

void bind_ilqr(nb::module_& m) {
  nb::enum_<IlqrMode> mode(m, "IlqrMode",
                           "iLQR variant: paper (Theorem 1 literally), robust (default), ddp (second order).");
  for (IlqrMode value : {IlqrMode::Paper, IlqrMode::Robust, IlqrMode::Ddp})  // the names: to_string's
    mode.value(to_string(value), value);
  nb::enum_<IlqrStatus>(m, "IlqrStatus", "Why the solver stopped.")
      .value("converged", IlqrStatus::Converged)
      .value("iteration_limit", IlqrStatus::IterationLimit)
      .value("line_search_failed", IlqrStatus::LineSearchFailed)
      .value("non_finite", IlqrStatus::NonFinite);

  nb::class_<IlqrSettings>(m, "IlqrSettings", "iLQR settings; every tolerance is relative (see the C++ header).")
      .def(nb::init<>())
      .def_rw("mode", &IlqrSettings::mode)
      .def_rw("max_iterations", &IlqrSettings::max_iterations)
      .def_rw("gradient_tolerance", &IlqrSettings::gradient_tolerance)
      .def_rw("cost_tolerance", &IlqrSettings::cost_tolerance)
      .def_rw("max_line_search", &IlqrSettings::max_line_search)
      .def_rw("line_search_factor", &IlqrSettings::line_search_factor)
      .def_rw("armijo", &IlqrSettings::armijo)
      .def_rw("reg_init", &IlqrSettings::reg_init)
      .def_rw("reg_min", &IlqrSettings::reg_min)
      .def_rw("reg_max", &IlqrSettings::reg_max)
      .def_rw("reg_factor", &IlqrSettings::reg_factor)
      .def_rw("full_box", &IlqrSettings::full_box)
      .def_rw("end_game", &IlqrSettings::end_game)
      .def_rw("end_game_contraction", &IlqrSettings::end_game_contraction)
      .def_rw("end_game_stall", &IlqrSettings::end_game_stall)
      .def("validate", &IlqrSettings::validate,
           "Raises finger_lq.InvalidArgument (a ValueError) naming the field if a value is out of range.")
      .def("__repr__", [](const IlqrSettings& s) {
        return Repr("IlqrSettings")("mode", to_string(s.mode))("max_iterations", s.max_iterations)(
                   "gradient_tolerance", s.gradient_tolerance)("cost_tolerance", s.cost_tolerance)("reg_init",
                                                                                                   s.reg_init)
            .str();
      });

  nb::class_<CostX>(m, "QuadraticCost",
                    "J = 1/2 (x_N - x*)' Qf (x_N - x*) + 1/2 sum_k dt [(x_k - x_ref)' Q (x_k - x_ref) + "
                    "(u_k - u_ref)' R (u_k - u_ref)] (eqs. 7, 9; docs/reference_problem.md).")
      .def(
          "__init__",
          [](CostX* c, const MatX& Q, const MatX& R, const MatX& Qf, const VecX& x_target,
             const std::optional<VecX>& x_ref, const std::optional<VecX>& u_ref) {
            new (c) CostX();
            c->Q = Q;
            c->R = R;
            c->Qf = Qf;
            c->x_target = x_target;
            c->x_ref = x_ref ? *x_ref : VecX::Zero(Q.rows());
            c->u_ref = u_ref ? *u_ref : VecX::Zero(R.rows());
            c->validate(Q.rows(), R.rows(), "QuadraticCost");
          },
          nb::arg("Q"), nb::arg("R"), nb::arg("Qf"), nb::arg("x_target"), nb::arg("x_ref") = nb::none(),
          nb::arg("u_ref") = nb::none())
      .def_static("terminal_and_effort", &CostX::terminal_and_effort, nb::arg("target"), nb::arg("r"),
                  nb::arg("qf") = 1.0, "Q = 0, R = r I, Qf = qf I: the paper's eq. 53 with r = 1e-4.")
      .def_rw("Q", &CostX::Q, "running state weight [1/s] (2n, 2n)")
      .def_rw("R", &CostX::R, "running control weight [1/s] (n, n)")
      .def_rw("Qf", &CostX::Qf, "terminal weight (2n, 2n)")
      .def_rw("x_target", &CostX::x_target, "x* (2n,)")
      .def_rw("x_ref", &CostX::x_ref, "running state reference (2n,)")
      .def_rw("u_ref", &CostX::u_ref, "running control reference (n,)")
      .def("__repr__", [](const CostX& c) {
        return Repr("QuadraticCost").shape("Q", c.Q).shape("R", c.R).shape("Qf", c.Qf)("x_target", c.x_target).str();
      });

  nb::class_<IlqrIteration>(m, "IlqrIteration", "One iteration of the trace (times in seconds).")
      .def_ro("iteration", &IlqrIteration::iteration)
      .def_ro("cost", &IlqrIteration::cost)
      .def_ro("cost_change", &IlqrIteration::cost_change)
      .def_ro("expected_change", &IlqrIteration::expected_change)
      .def_ro("step", &IlqrIteration::step)
      .def_ro("regularization", &IlqrIteration::regularization)
      .def_ro("gradient_norm", &IlqrIteration::gradient_norm)
      .def_ro("relative_gradient", &IlqrIteration::relative_gradient)
      .def_ro("line_search_trials", &IlqrIteration::line_search_trials)
      .def_ro("second_order", &IlqrIteration::second_order)
      .def_ro("derivatives_s", &IlqrIteration::derivatives_s)
      .def_ro("backward_s", &IlqrIteration::backward_s)
      .def_ro("forward_s", &IlqrIteration::forward_s)
      .def("__repr__", [](const IlqrIteration& it) {
        return Repr("IlqrIteration")("iteration", it.iteration)("cost", it.cost)("step", it.step)(
                   "regularization", it.regularization)("relative_gradient", it.relative_gradient)
            .str();
      });

  nb::class_<ResultX>(m, "IlqrResult", "Trajectory, feedback law u = u_k - K_k (x - x_k), history and status.")
      .def_prop_ro(
          "x", [](const ResultX& r) { return stack_rows(r.x); }, "states (N+1, 2n)")
      .def_prop_ro(
          "u", [](const ResultX& r) { return stack_rows(r.u); }, "controls [N m] (N, n)")
      .def_prop_ro(
          "K", [](const ResultX& r) { return stack_gains(r.K); }, nb::rv_policy::move, "feedback gains (N, n, 2n)")
      .def_prop_ro(
          "k", [](const ResultX& r) { return stack_rows(r.k); }, "feedforward steps (N, n)")
      .def_ro("cost_history", &ResultX::cost_history)
      .def_ro("trace", &ResultX::trace)
      .def_ro("status", &ResultX::status)
      .def_ro("mode", &ResultX::mode)
      .def_ro("iterations", &ResultX::iterations)
      .def_ro("cost", &ResultX::cost)
      .def_ro("gradient_norm", &ResultX::gradient_norm)
      .def_ro("relative_gradient", &ResultX::relative_gradient)
      .def_ro("dt", &ResultX::dt)
      .def_prop_ro("converged", &ResultX::converged)
      .def_prop_ro("horizon", &ResultX::horizon)
      .def("brief_report", &ResultX::brief_report)
      .def("__repr__", [](const ResultX& r) {
        return Repr("IlqrResult")("status", to_string(r.status))("mode", to_string(r.mode))("iterations", r.iterations)(
                   "cost", r.cost)("relative_gradient", r.relative_gradient)("horizon", r.horizon())("dt", r.dt)
            .str();
      });

  nb::class_<PySolver>(m, "Ilqr", "Free-motion iLQR on the chain with explicit Euler (eq. 8), Theorem 1.")
      .def(nb::init<const ChainX&, const CostX&, double, int, const IlqrSettings&, const std::string&>(),
           nb::arg("chain"), nb::arg("cost"), nb::arg("dt"), nb::arg("horizon"), nb::arg("settings") = IlqrSettings(),
           nb::arg("engine") = "auto",
           "engine: 'auto' (the fixed-size n = 3 engine for a 3-link chain, the run-time-sized one otherwise) or\n"
           "'dynamic' (the run-time-sized one for any n: for comparisons and benchmarks).")
      .def(
          "solve",
          [](PySolver& s, const VecX& x0, const std::optional<MatX>& u_init) {
            return s.visit([&](auto& sv) {
              using Solver = std::decay_t<decltype(sv)>;
              using VecS = typename Solver::VecS;
              using VecU = typename Solver::VecU;
              check_vector(x0, sv.nx(), "Ilqr.solve", "x0");
              const VecS start = x0;
              std::optional<std::vector<VecU>> seq;
              if (u_init) seq = controls_from<VecU>(*u_init, sv.horizon(), sv.nu(), "Ilqr.solve");
              {
                nb::gil_scoped_release release;
                if (seq)
                  sv.solve(start, *seq);
                else
                  sv.solve(start);
              }
              return as_dynamic(sv.result());
            });
          },
          nb::arg("x0"), nb::arg("u_init") = nb::none(),
          "Solves from x0 (2n,), from zero torque or warm-started from u_init (N, n). Returns an IlqrResult copy.")
      .def(
          "set_control_bounds",
          [](PySolver& s, const VecX& lo, const VecX& hi) {
            s.visit([&](auto& sv) {
              using VecU = typename std::decay_t<decltype(sv)>::VecU;
              check_vector(lo, sv.nu(), "Ilqr.set_control_bounds", "lower");
              check_vector(hi, sv.nu(), "Ilqr.set_control_bounds", "upper");
              sv.set_control_bounds(VecU(lo), VecU(hi));
            });
          },
          nb::arg("lower"), nb::arg("upper"), "Box bounds lower <= u_k <= upper [N m] (n,) each.")
      .def("clear_control_bounds", [](PySolver& s) { s.visit([](auto& sv) { sv.clear_control_bounds(); }); })
      .def(
          "set_surface_clearance",
          [](PySolver& s, const Constraint<Dynamic>& surface, const SurfaceClearanceSettings& settings) {
            s.set_free_term(surface, settings, "Ilqr.set_surface_clearance",
                            [&](auto& t, const auto& sv, const auto& chain, const Constraint<1>& line) {
                              using Term = typename std::decay_t<decltype(t.clearance)>::element_type;
                              t.clearance = settings.enabled()
                                                ? std::make_unique<Term>(chain, line, settings, sv.dt(), sv.horizon())
                                                : nullptr;
                            });
          },
          nb::arg("surface"), nb::arg("settings"),
          "Adds the clearance penalty dt w/2 max(0, Phi + margin_k)^2 to the running cost (the task's\n"
          "free_phase.clearance_method: penalty); weight 0 removes it. surface: one line (Constraint.line).")
      .def(
          "set_landing_speed",
          [](PySolver& s, const Constraint<Dynamic>& surface, const LandingSpeedSettings& settings) {
            s.set_free_term(surface, settings, "Ilqr.set_landing_speed",
                            [&](auto& t, const auto&, const auto& chain, const Constraint<1>& line) {
                              using Term = typename std::decay_t<decltype(t.landing)>::element_type;
                              t.landing = settings.enabled() ? std::make_unique<Term>(chain, line, settings) : nullptr;
                            });
          },
          nb::arg("surface"), nb::arg("settings"),
          "Adds the soft-landing term (the task's free_phase.landing_weight, landing_band); weight 0 removes it.")
      .def(
          "clear_running_terms",
          [](PySolver& s) {
            s.visit([&](auto& sv) {
              auto& t = s.terms<std::decay_t<decltype(sv)>>();
              t.clearance.reset();
              t.landing.reset();
              sv.set_running_penalty(t.active());
            });
          },
          "Removes the clearance penalty and the landing term: eq. 9's cost alone.")
      .def(
          "solve_with_clearance",
          [](PySolver& s, const VecX& x0, const Constraint<Dynamic>& surface, const SurfaceClearanceSettings& clearance,
             const ClearanceLagrangianSettings& settings) {
            return s.visit([&](auto& sv) {
              using Solver = std::decay_t<decltype(sv)>;
              constexpr int N = Solver::NU;
              using VecS = typename Solver::VecS;
              const char* where = "Ilqr.solve_with_clearance";
              check_vector(x0, sv.nx(), where, "x0");
              const Constraint<1> line = line_surface(surface, where);
              detail::require(clearance.enabled(),
                              std::string(where) + ": clearance.weight must be > 0 (it turns the constraint on), got " +
                                  detail::fmt(clearance.weight),
                              "clearance.weight");
              auto& t = s.terms<Solver>();
              // The augmented term replaces the clearance penalty for this solve; the landing term stays beside it.
              ClearanceLagrangian<N, 1, Solver::NX> al(PySolver::chain_for<Solver>(s.params), line, clearance,
                                                       settings, sv.dt(), sv.horizon());
              const PenaltySum<Solver::NX> al_and_landing(&al, t.landing.get());
              const RunningPenalty<Solver::NX>* before = sv.running_penalty();
              sv.set_running_penalty(t.landing ? static_cast<const RunningPenalty<Solver::NX>*>(&al_and_landing)
                                               : &al);
              const VecS start = x0;
              ClearanceLagrangianOutcome out;
              try {
                nb::gil_scoped_release release;
                out = finger_lq::solve_with_clearance(sv, al, start, [](const auto&, const auto&) {});
              } catch (...) {
                sv.set_running_penalty(before);
                throw;
              }
              sv.set_running_penalty(before);
              return std::make_pair(as_dynamic(sv.result()), out);
            });
          },
          nb::arg("x0"), nb::arg("surface"), nb::arg("clearance"),
          nb::arg("settings") = ClearanceLagrangianSettings(),
          "Solves from x0 (zero torque) with the clearance as the constraint Phi(H(theta_k)) + margin_k <= 0, by the\n"
          "augmented Lagrangian's outer loop (the task's free_phase.clearance_method: augmented_lagrangian), the\n"
          "landing term beside it if set. Returns (IlqrResult of the last inner solve, ClearanceLagrangianOutcome).")
      .def_prop_rw(
          "settings", [](const PySolver& s) { return s.visit([](const auto& sv) { return sv.settings(); }); },
          [](PySolver& s, const IlqrSettings& st) { s.visit([&](auto& sv) { sv.set_settings(st); }); })
      .def_prop_ro("horizon", [](const PySolver& s) { return s.visit([](const auto& sv) { return sv.horizon(); }); })
      .def_prop_ro("uses_fixed_size", &PySolver::uses_fixed_size,
                   "True when the fixed-size engine (n = 3, compiled into the library) runs this solver.")
      .def("__repr__",
           [](const PySolver& s) {
             return s.visit([&](const auto& sv) {
               return Repr("Ilqr")("n", sv.nu())("horizon", sv.horizon())("dt", sv.dt())(
                          "mode", to_string(sv.settings().mode))
                   .str();
             });
           })
      .def_prop_ro("dt", [](const PySolver& s) { return s.visit([](const auto& sv) { return sv.dt(); }); })
      .def(
          "total_cost",
          [](const PySolver& s, const MatX& x, const MatX& u) {
            return s.visit([&](const auto& sv) {
              using Solver = std::decay_t<decltype(sv)>;
              using VecS = typename Solver::VecS;
              using VecU = typename Solver::VecU;
              detail::require_size(x.rows(), sv.horizon() + 1, "Ilqr.total_cost", "x (rows)");
              detail::require_size(x.cols(), sv.nx(), "Ilqr.total_cost", "x (columns)");
              const auto useq = controls_from<VecU>(u, sv.horizon(), sv.nu(), "Ilqr.total_cost", "u");
              std::vector<VecS> xseq(x.rows());
              for (Eigen::Index k = 0; k < x.rows(); ++k) xseq[k] = x.row(k).transpose();
              return sv.total_cost(xseq, useq);
            });
          },
          nb::arg("x"), nb::arg("u"), "The discrete cost J of a trajectory x (N+1, 2n), u (N, n).");

  nb::class_<NativeIlqrPolicy>(
      m, "IlqrPolicy",
      "The feedback law u(x, k) = u_k - K_k (x - x_k) of an IlqrResult. A native policy: simulate() runs it in C++, "
      "with no Python call per step (on the fixed-size engine for n = 3); calling it, policy(x, t, k), gives "
      "feedback(x, k).")
      .def(
          "__init__",
          [](NativeIlqrPolicy* p, const ResultX& r, const std::string& engine) {
            const bool fixed = wants_fixed_engine(engine, "IlqrPolicy");
            NativeIlqrPolicy law;  // built first: a throwing constructor leaves *p unconstructed, as nanobind expects
            if (fixed && !r.u.empty() && !r.x.empty() && r.u[0].size() == 3 && r.x[0].size() == 6)
              law.fixed.emplace(as_fixed(r));
            else
              law.dynamic.emplace(r);
            new (p) NativeIlqrPolicy(std::move(law));
          },
          nb::arg("result"), nb::arg("engine") = "auto",
          "engine: 'auto' (the fixed-size n = 3 law for a 3-link result, the run-time-sized one otherwise) or\n"
          "'dynamic' (the run-time-sized one always: for comparisons).")
      .def(
          "feedback",
          [](const NativeIlqrPolicy& p, const VecX& x, int k) {
            return p.visit([&](const auto& law) {
              check_vector(x, law.nx(), "IlqrPolicy.feedback", "x");
              return VecX(law.feedback(x, k));
            });
          },
          nb::arg("x"), nb::arg("k"), "u_k - K_k (x - x_k) [N m] (n,); k clamped into [0, N-1].")
      .def(
          "__call__",
          [](const NativeIlqrPolicy& p, const VecX& x, double, int k) {
            return p.visit([&](const auto& law) {
              check_vector(x, law.nx(), "IlqrPolicy", "x");
              return VecX(law.feedback(x, k));
            });
          },
          nb::arg("x"), nb::arg("t"), nb::arg("k"), "The policy protocol of simulate(): feedback(x, k).")
      .def(
          "feedback_at_time",
          [](const NativeIlqrPolicy& p, const VecX& x, double t) {
            return p.visit([&](const auto& law) {
              check_vector(x, law.nx(), "IlqrPolicy.feedback_at_time", "x");
              return VecX(law.feedback_at_time(x, t));
            });
          },
          nb::arg("x"), nb::arg("t"), "feedback(x, floor(t / dt)).")
      .def(
          "index_at",
          [](const NativeIlqrPolicy& p, double t) { return p.visit([&](const auto& l) { return l.index_at(t); }); },
          nb::arg("t"))
      .def(
          "set_control_bounds",
          [](NativeIlqrPolicy& p, const VecX& lo, const VecX& hi) {
            p.visit([&](auto& law) {
              using VecU = typename std::decay_t<decltype(law)>::VecU;
              check_vector(lo, law.nu(), "IlqrPolicy.set_control_bounds", "lower");
              check_vector(hi, law.nu(), "IlqrPolicy.set_control_bounds", "upper");
              law.set_control_bounds(VecU(lo), VecU(hi));
            });
          },
          nb::arg("lower"), nb::arg("upper"))
      .def_prop_ro("horizon",
                   [](const NativeIlqrPolicy& p) { return p.visit([](const auto& l) { return l.horizon(); }); })
      .def_prop_ro("dt", [](const NativeIlqrPolicy& p) { return p.visit([](const auto& l) { return l.dt(); }); })
      .def_prop_ro(
          "uses_fixed_size", [](const NativeIlqrPolicy& p) { return p.fixed.has_value(); },
          "True when the fixed-size law (n = 3, compiled into the library) is held.")
      .def("__repr__", [](const NativeIlqrPolicy& p) {
        return p.visit([](const auto& l) {
          return Repr("IlqrPolicy")("n", l.nu())("horizon", l.horizon())("dt", l.dt()).str();
        });
      });
}

}  // namespace finger_lq::python
