// Binds the hybrid simulator (sim/*.hpp): SimSettings, the enums, the events, SwitchedPolicy and simulate(),
// which runs a policy and returns the samples as numpy arrays. The policy is a Python callable, called every
// control period, or a native one (IlqrPolicy, ConstrainedLqController, a SwitchedPolicy of them:
// native_policy.hpp), which runs in C++ with no Python call. simulate() runs the fixed-size engine
// (HybridSimulator<3, 1>, compiled into the library) for a 3-link chain on one surface and the
// run-time-sized one otherwise; the caller sees one result type either way.
// Marshalling only: the numerics are HybridSimulator's and the policies'.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include "bindings.hpp"
#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/delayed_policy.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"
#include "native_policy.hpp"
#include "repr.hpp"

namespace finger_lq::python {

namespace {

using SimX = HybridSimulator<Dynamic, Dynamic>;
using Sim3 = HybridSimulator<3, 1>;
using SampleX = Sample<Dynamic, Dynamic>;
using EventX = ContactEvent<Dynamic, Dynamic>;
using RowMat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using IntVec = Eigen::Matrix<int, Eigen::Dynamic, 1>;
using BoolVec = Eigen::Matrix<bool, Eigen::Dynamic, 1>;

//! A simulation's samples as arrays, one row per control instant t_k = k dt (k = 0..K).
struct SimResult {
  SimStatus status = SimStatus::Ok;
  int steps_completed = 0;
  int pulling_samples = 0;
  double first_pull_time = NAN;
  double contact_time = NAN;
  double impact_impulse = NAN;
  VecX t;  // (K+1,)
  IntVec step, phase, controller;
  BoolVec pulling;
  RowMat theta, thetadot, tau, lambda, tip, tip_velocity, phi, phidot, force;
  std::vector<EventX> events;
  std::string report;
};

template <class SampleT, class Get>
RowMat rows_of(const std::vector<SampleT>& samples, Eigen::Index cols, Get get) {
  RowMat A(static_cast<Eigen::Index>(samples.size()), cols);
  for (std::size_t i = 0; i < samples.size(); ++i) A.row(static_cast<Eigen::Index>(i)) = get(samples[i]).transpose();
  return A;
}

// A sample or event of either engine as the run-time-sized one Python sees (a copy).
template <int N, int M>
SampleX to_dynamic(const Sample<N, M>& s) {
  SampleX d;
  d.t = s.t;
  d.step = s.step;
  d.phase = s.phase;
  d.controller = s.controller;
  d.pulling = s.pulling;
  d.theta = s.theta;
  d.thetadot = s.thetadot;
  d.tau = s.tau;
  d.lambda = s.lambda;
  d.tip = s.tip;
  d.tip_velocity = s.tip_velocity;
  d.phi = s.phi;
  d.phidot = s.phidot;
  d.force = s.force;
  return d;
}

template <int N, int M>
EventX to_dynamic(const ContactEvent<N, M>& e) {
  EventX d;
  d.kind = e.kind;
  d.t = e.t;
  d.bracket = e.bracket;
  d.step = e.step;
  d.bounced = e.bounced;
  d.impulse = e.impulse;
  d.phidot_before = e.phidot_before;
  d.phidot_after = e.phidot_after;
  d.energy_loss = e.energy_loss;
  d.before = to_dynamic(e.before);
  d.after = to_dynamic(e.after);
  return d;
}

template <int N, int M>
SimResult to_result(const Trajectory<N, M>& tr, int n, int m) {
  SimResult r;
  r.status = tr.status;
  r.steps_completed = tr.steps_completed;
  r.pulling_samples = tr.pulling_samples;
  r.first_pull_time = tr.first_pull_time;
  r.contact_time = tr.contact_time();
  r.impact_impulse = tr.impact_impulse();
  const auto& s = tr.samples;
  const auto K1 = static_cast<Eigen::Index>(s.size());
  r.t.resize(K1);
  r.step.resize(K1);
  r.phase.resize(K1);
  r.controller.resize(K1);
  r.pulling.resize(K1);
  for (Eigen::Index i = 0; i < K1; ++i) {
    const auto& x = s[static_cast<std::size_t>(i)];
    r.t[i] = x.t;
    r.step[i] = x.step;
    r.phase[i] = static_cast<int>(x.phase);
    r.controller[i] = x.controller;
    r.pulling[i] = x.pulling;
  }
  r.theta = rows_of(s, n, [](const auto& x) -> const auto& { return x.theta; });
  r.thetadot = rows_of(s, n, [](const auto& x) -> const auto& { return x.thetadot; });
  r.tau = rows_of(s, n, [](const auto& x) -> const auto& { return x.tau; });
  r.lambda = rows_of(s, m, [](const auto& x) -> const auto& { return x.lambda; });
  r.tip = rows_of(s, 2, [](const auto& x) -> const auto& { return x.tip; });
  r.tip_velocity = rows_of(s, 2, [](const auto& x) -> const auto& { return x.tip_velocity; });
  r.phi = rows_of(s, m, [](const auto& x) -> const auto& { return x.phi; });
  r.phidot = rows_of(s, m, [](const auto& x) -> const auto& { return x.phidot; });
  r.force = rows_of(s, 2, [](const auto& x) -> const auto& { return x.force; });
  r.events.reserve(tr.events.size());
  for (const auto& e : tr.events) r.events.push_back(to_dynamic(e));
  r.report = tr.brief_report();
  return r;
}

//! The Python policy: policy(x, t, k) -> tau or (tau, controller_id).
Command<Dynamic> call_python_policy(const nb::callable& policy, const VecX& x, double t, int k, int n) {
  nb::object out = policy(x, t, k);
  Command<Dynamic> c;
  if (nb::isinstance<nb::tuple>(out)) {
    nb::tuple tup = nb::borrow<nb::tuple>(out);
    if (tup.size() != 2)
      throw InvalidArgument("simulate: policy must return tau or (tau, controller_id), got a tuple of " +
                            std::to_string(tup.size()));
    c.tau = nb::cast<VecX>(tup[0]);
    c.controller = nb::cast<int>(tup[1]);
  } else {
    c.tau = nb::cast<VecX>(out);
    c.controller = 0;
  }
  if (c.tau.size() != n)
    throw InvalidArgument("simulate: policy torque must have size " + std::to_string(n) + ", got " +
                          std::to_string(c.tau.size()) + " (at step k = " + std::to_string(k) + ")");
  return c;
}

// One law of the policy simulate() runs, at the engine's sizes (N = 3 or Dynamic): a Python callable, or a native
// law, called with step k - step_offset. Native laws hold the fixed-size object (N = 3) or either one (Dynamic:
// a fixed-size law there converts the state, e.g. engine="dynamic" with n = 3); the resolver below picks the
// engine so that an N = 3 leaf only ever holds fixed-size laws. For N = 3 a native call allocates nothing.
template <int N>
struct PolicyLeaf {
  static constexpr int S = state_dim(N);
  nb::handle python;  // a Python callable (borrowed: simulate's argument keeps it alive), or
  const FeedbackPolicy<6, 3>* ilqr3 = nullptr;
  const FeedbackPolicy<Dynamic, Dynamic>* ilqr_x = nullptr;
  const ConstrainedLqController<3, 1>* lq3 = nullptr;
  const ConstrainedLqController<Dynamic, Dynamic>* lq_x = nullptr;
  int n = 0;
  int step_offset = 0;

  Command<N> operator()(const Vec<S>& x, Scalar t, int k) const {
    const int kk = k - step_offset;
    if constexpr (N == Dynamic) {
      if (ilqr_x) return {ilqr_x->feedback(x, kk), 0};
      if (lq_x) return {lq_x->compute(x, kk), 0};
      if (ilqr3) return {VecX(ilqr3->feedback(Vec<6>(x), kk)), 0};
      if (lq3) return {VecX(lq3->compute(Vec<6>(x), kk)), 0};
    } else {
      if (ilqr3) return {ilqr3->feedback(x, kk), 0};
      if (lq3) return {lq3->compute(x, kk), 0};
    }
    // A Python part: simulate() keeps the GIL for the whole run when there is one (it releases it only without).
    const Command<Dynamic> c = call_python_policy(nb::borrow<nb::callable>(python), x, t, kk, n);
    return {Vec<N>(c.tau), c.controller};
  }
};

// The policy simulate() runs: one leaf, or two switched at a step (sim/command.hpp's SwitchedPolicy, as
// the task's simulation stage uses it). One type per engine, so that the simulator's loop is compiled
// twice per engine (with and without a delay) whatever the policy.
template <int N>
struct EnginePolicy {
  PolicyLeaf<N> single;
  std::optional<SwitchedPolicy<N, PolicyLeaf<N>, PolicyLeaf<N>>> switched;

  Command<N> operator()(const Vec<state_dim(N)>& x, Scalar t, int k) {
    return switched ? (*switched)(x, t, k) : single(x, t, k);
  }
};

// What a policy object is, before an engine is chosen.
struct LeafSpec {
  nb::handle python;
  const NativeIlqrPolicy* ilqr = nullptr;
  const NativeContactController* lq = nullptr;
  int step_offset = 0;

  bool is_python() const { return !ilqr && !lq; }
  bool has_fixed() const { return ilqr ? ilqr->fixed.has_value() : lq ? lq->fixed.has_value() : true; }

  template <int N>
  PolicyLeaf<N> at(int n) const {
    PolicyLeaf<N> leaf;
    leaf.n = n;
    leaf.step_offset = step_offset;
    if (ilqr) {
      leaf.ilqr3 = ilqr->fixed ? &*ilqr->fixed : nullptr;
      if constexpr (N == Dynamic) leaf.ilqr_x = ilqr->dynamic ? &*ilqr->dynamic : nullptr;
    } else if (lq) {
      leaf.lq3 = lq->fixed ? &*lq->fixed : nullptr;
      if constexpr (N == Dynamic) leaf.lq_x = lq->dynamic ? &*lq->dynamic : nullptr;
    } else {
      leaf.python = python;
    }
    return leaf;
  }
};

// A native law or a Python callable as a leaf, checked against the chain (n joints) and surface (m constraints).
// `what` names it in the message ("policy", "policy.second"); the error's field is simulate's argument, "policy".
LeafSpec leaf_of(nb::handle h, int n, int m, const std::string& what) {
  LeafSpec spec;
  if (nb::isinstance<NativeIlqrPolicy>(h)) {
    spec.ilqr = nb::inst_ptr<NativeIlqrPolicy>(h);
    detail::require(spec.ilqr->n() == n,
                    "simulate: " + what + " is an IlqrPolicy for n = " + std::to_string(spec.ilqr->n()) +
                        " joints, the chain has " + std::to_string(n),
                    "policy");
  } else if (nb::isinstance<NativeContactController>(h)) {
    spec.lq = nb::inst_ptr<NativeContactController>(h);
    detail::require(spec.lq->n() == n && spec.lq->m() == m,
                    "simulate: " + what + " is a ConstrainedLqController for n = " + std::to_string(spec.lq->n()) +
                        " joints on m = " + std::to_string(spec.lq->m()) + " constraints, the chain has " +
                        std::to_string(n) + " joints and the surface " + std::to_string(m) + " constraints",
                    "policy");
  } else {
    spec.python = h;
  }
  return spec;
}

}  // namespace

void bind_sim(nb::module_& m) {
  nb::enum_<ContactModel>(m, "ContactModel", "How a contact holds once established.")
      .value("Bilateral", ContactModel::Bilateral, "the paper: stays on the surface, a pulling lambda is flagged")
      .value("Unilateral", ContactModel::Unilateral, "lifts off when lambda would become negative");
  nb::enum_<Phase>(m, "Phase", "Mode of the hybrid system.")
      .value("Free", Phase::Free)
      .value("Contact", Phase::Contact);
  nb::enum_<EventKind>(m, "EventKind").value("Touchdown", EventKind::Touchdown).value("Liftoff", EventKind::Liftoff);
  nb::enum_<SimStatus>(m, "SimStatus", "How a simulation ended (a failure is a status, not an exception).")
      .value("Ok", SimStatus::Ok)
      .value("NonFiniteTorque", SimStatus::NonFiniteTorque)
      .value("NonFiniteState", SimStatus::NonFiniteState)
      .value("SingularConstraint", SimStatus::SingularConstraint)
      .value("TooManyEvents", SimStatus::TooManyEvents)
      .value("ProjectionFailed", SimStatus::ProjectionFailed);

  nb::class_<SimSettings>(m, "SimSettings",
                          "Settings of the hybrid simulator (SI units; see sim/sim_settings.hpp for each default).")
      .def(nb::init<>())
      .def_rw("dt", &SimSettings::dt, "control period [s]; the policy's torque is held over it")
      .def_rw("substeps", &SimSettings::substeps, "RK4 substeps per control period (>= 1)")
      .def_rw("t_final", &SimSettings::t_final, "final time [s], a whole number of dt")
      .def_rw("event_tolerance", &SimSettings::event_tolerance, "touchdown/liftoff time tolerance [s]")
      .def_rw("restitution", &SimSettings::restitution, "coefficient of restitution e in [0, 1]; 0: plastic")
      .def_rw("min_bounce_velocity", &SimSettings::min_bounce_velocity,
              "approach speeds below this [m/s] are plastic even with e > 0")
      .def_rw("contact_model", &SimSettings::contact_model, "Bilateral (the paper) or Unilateral")
      .def_rw("baumgarte_alpha", &SimSettings::baumgarte_alpha, "Baumgarte rate [1/s] of the drift control; 0: off")
      .def_rw("project", &SimSettings::project, "project onto Phi = 0, J_Phi thetadot = 0 after each contact substep")
      .def_rw("projection_tolerance", &SimSettings::projection_tolerance, "|Phi| tolerance of the projection [m]")
      .def_rw("projection_max_iterations", &SimSettings::projection_max_iterations)
      .def_rw("event_max_iterations", &SimSettings::event_max_iterations)
      .def_rw("max_events", &SimSettings::max_events, "capacity of the event list")
      .def_rw("start_in_contact", &SimSettings::start_in_contact, "start on the surface (x0 projected onto it)")
      .def_rw("start_contact_tolerance", &SimSettings::start_contact_tolerance,
              "largest |Phi(x0)| [m] accepted with start_in_contact")
      .def_prop_ro("steps", &SimSettings::steps, "number of control steps K = t_final / dt")
      .def("__repr__",
           [](const SimSettings& s) {
             return Repr("SimSettings")("dt", s.dt)("substeps", s.substeps)("t_final", s.t_final)(
                        "contact_model", to_string(s.contact_model))("restitution", s.restitution)("start_in_contact",
                                                                                                   s.start_in_contact)
                 .str();
           })
      .def("validate", &SimSettings::validate,
           "Raises finger_lq.InvalidArgument (a ValueError) naming the field (its .field) if a setting is wrong.");

  nb::class_<SampleX>(m, "Sample", "One instant of a simulation (an event's before/after).")
      .def_ro("t", &SampleX::t, "time [s]")
      .def_ro("step", &SampleX::step, "control interval k")
      .def_ro("phase", &SampleX::phase)
      .def_ro("controller", &SampleX::controller, "active controller id")
      .def_ro("pulling", &SampleX::pulling, "in contact with lambda < 0")
      .def_ro("theta", &SampleX::theta, "[rad] (n,)")
      .def_ro("thetadot", &SampleX::thetadot, "[rad/s] (n,)")
      .def_ro("tau", &SampleX::tau, "[N m] (n,)")
      .def_ro("lambda_", &SampleX::lambda, "[N] (m,); > 0 presses")
      .def_ro("tip", &SampleX::tip, "fingertip position [m] (2,)")
      .def_ro("tip_velocity", &SampleX::tip_velocity, "[m/s] (2,)")
      .def_ro("phi", &SampleX::phi, "Phi [m] (m,)")
      .def_ro("phidot", &SampleX::phidot, "J_Phi thetadot [m/s] (m,)")
      .def_ro("force", &SampleX::force, "f = (dPhi/dp)^T lambda [N] (2,)")
      .def("__repr__", [](const SampleX& s) {
        return Repr("Sample")("t", s.t)("step", s.step)("phase", to_string(s.phase))("controller", s.controller)(
                   "theta", s.theta)
            .str();
      });

  nb::class_<EventX>(m, "ContactEvent", "A touchdown (with its impact) or a liftoff, located inside its substep.")
      .def_ro("kind", &EventX::kind)
      .def_ro("t", &EventX::t, "event time [s]")
      .def_ro("bracket", &EventX::bracket, "width of the final bracket of t [s]")
      .def_ro("step", &EventX::step, "control interval containing the event")
      .def_ro("bounced", &EventX::bounced, "the impact left the surface (e > 0)")
      .def_ro("impulse", &EventX::impulse, "impulse P [N s] (m,); > 0 presses")
      .def_ro("phidot_before", &EventX::phidot_before, "normal velocity before [m/s] (m,)")
      .def_ro("phidot_after", &EventX::phidot_after, "normal velocity after [m/s] (m,)")
      .def_ro("energy_loss", &EventX::energy_loss, "kinetic energy removed [J]")
      .def_ro("before", &EventX::before)
      .def_ro("after", &EventX::after)
      .def("__repr__", [](const EventX& e) {
        return std::string("ContactEvent(") + to_string(e.kind) + ", t=" + detail::fmt(e.t) + ")";
      });

  nb::class_<SimResult>(m, "SimResult",
                        "A simulation's samples on the control grid t_k = k dt (k = 0..K) as numpy arrays, "
                        "and its events. Row k holds the torque applied on [t_k, t_k+1); the last row repeats it.")
      .def_ro("status", &SimResult::status)
      .def_ro("steps_completed", &SimResult::steps_completed)
      .def_ro("pulling_samples", &SimResult::pulling_samples, "samples in contact with lambda < 0")
      .def_ro("first_pull_time", &SimResult::first_pull_time, "[s], NaN if none")
      .def_ro("contact_time", &SimResult::contact_time, "first touchdown [s], NaN if none")
      .def_ro("impact_impulse", &SimResult::impact_impulse, "impulse of the first touchdown [N s], NaN if none")
      .def_ro("t", &SimResult::t, "[s] (K+1,)")
      .def_ro("step", &SimResult::step, "(K+1,)")
      .def_ro("phase", &SimResult::phase, "(K+1,) 0 free, 1 contact")
      .def_ro("controller", &SimResult::controller, "(K+1,) active controller id")
      .def_ro("pulling", &SimResult::pulling, "(K+1,) bool")
      .def_ro("theta", &SimResult::theta, "[rad] (K+1, n)")
      .def_ro("thetadot", &SimResult::thetadot, "[rad/s] (K+1, n)")
      .def_ro("tau", &SimResult::tau, "[N m] (K+1, n)")
      .def_ro("lambda_", &SimResult::lambda, "[N] (K+1, m); > 0 presses, 0 in free motion")
      .def_ro("tip", &SimResult::tip, "[m] (K+1, 2)")
      .def_ro("tip_velocity", &SimResult::tip_velocity, "[m/s] (K+1, 2)")
      .def_ro("phi", &SimResult::phi, "[m] (K+1, m)")
      .def_ro("phidot", &SimResult::phidot, "[m/s] (K+1, m)")
      .def_ro("force", &SimResult::force, "contact force f [N] (K+1, 2)")
      .def_ro("events", &SimResult::events)
      .def("brief_report", [](const SimResult& r) { return r.report; })
      .def("__repr__", [](const SimResult& r) {
        return Repr("SimResult")("status", to_string(r.status))("steps_completed", r.steps_completed)(
                   "samples", r.t.size())("contact_time", r.contact_time)("events", r.events.size())("pulling_samples",
                                                                                                     r.pulling_samples)
            .str();
      });

  nb::class_<NativeSwitchedPolicy>(
      m, "SwitchedPolicy",
      "One policy for the steps k < k_switch, another from k_switch on, as the paper's tapping run switches from the "
      "free-phase iLQR law to the contact law (sim/command.hpp). first, second: an IlqrPolicy, a "
      "ConstrainedLqController or a Python callable policy(x, t, k); second is called with step k - second_offset "
      "(the task: the step at which the contact design's horizon starts). Each torque is tagged with first_id or "
      "second_id (a Python part's own id is replaced). A native policy: simulate() runs it in C++ when both parts "
      "are native; calling it, policy(x, t, k), gives (tau, controller_id).")
      .def(
          "__init__",
          [](NativeSwitchedPolicy* p, nb::callable first, nb::callable second, int k_switch, int first_id,
             int second_id, int second_offset) {
            for (const auto& [part, name] : {std::pair{first, "first"}, std::pair{second, "second"}})
              detail::require(!nb::isinstance<NativeSwitchedPolicy>(part),
                              std::string("SwitchedPolicy: ") + name +
                                  " must be an IlqrPolicy, a ConstrainedLqController or a Python callable, not a "
                                  "SwitchedPolicy",
                              name);
            detail::require(k_switch >= 0, "SwitchedPolicy: k_switch must be >= 0, got " + std::to_string(k_switch),
                            "k_switch");
            detail::require(second_offset >= 0,
                            "SwitchedPolicy: second_offset must be >= 0, got " + std::to_string(second_offset),
                            "second_offset");
            const auto joints = [](const nb::handle& h) {
              if (nb::isinstance<NativeIlqrPolicy>(h)) return nb::inst_ptr<NativeIlqrPolicy>(h)->n();
              if (nb::isinstance<NativeContactController>(h)) return nb::inst_ptr<NativeContactController>(h)->n();
              return -1;  // a Python callable: checked at each call
            };
            const int n1 = joints(first), n2 = joints(second);
            detail::require(n1 < 0 || n2 < 0 || n1 == n2,
                            "SwitchedPolicy: second is for n = " + std::to_string(n2) + " joints, first for n = " +
                                std::to_string(n1),
                            "second");
            new (p) NativeSwitchedPolicy{std::move(first), std::move(second), k_switch, first_id, second_id,
                                         second_offset};
          },
          nb::arg("first"), nb::arg("second"), nb::arg("k_switch"), nb::arg("first_id") = 0, nb::arg("second_id") = 1,
          nb::arg("second_offset") = 0)
      .def_ro("first", &NativeSwitchedPolicy::first)
      .def_ro("second", &NativeSwitchedPolicy::second)
      .def_ro("k_switch", &NativeSwitchedPolicy::k_switch, "the first step of second")
      .def_ro("first_id", &NativeSwitchedPolicy::first_id)
      .def_ro("second_id", &NativeSwitchedPolicy::second_id)
      .def_ro("second_offset", &NativeSwitchedPolicy::second_offset, "second sees step k - second_offset")
      .def(
          "__call__",
          [](const NativeSwitchedPolicy& p, nb::handle x, double t, int k) {
            const bool before = k < p.k_switch;
            nb::object out = before ? p.first(x, t, k) : p.second(x, t, k - p.second_offset);
            if (nb::isinstance<nb::tuple>(out)) out = nb::borrow<nb::tuple>(out)[0];
            return nb::make_tuple(out, before ? p.first_id : p.second_id);
          },
          nb::arg("x"), nb::arg("t"), nb::arg("k"), "The policy protocol of simulate(): (tau, controller_id).")
      .def("__repr__", [](const NativeSwitchedPolicy& p) {
        const auto name = [](const nb::object& o) { return std::string(nb::type_name(o.type()).c_str()); };
        return Repr("SwitchedPolicy")("first", name(p.first))("second", name(p.second))("k_switch", p.k_switch)(
                   "second_offset", p.second_offset)
            .str();
      });

  m.def(
      "simulate",
      [](const Chain<Dynamic>& chain, const Constraint<Dynamic>& surface, const VecX& x0, nb::callable policy,
         const SimSettings& settings, const std::string& engine, int delay_steps,
         const std::optional<VecX>& initial_torque) {
        detail::require(engine == "auto" || engine == "dynamic",
                        "simulate: engine must be 'auto' or 'dynamic', got '" + engine + "'", "engine");
        detail::require(delay_steps >= 0, "simulate: delay_steps must be >= 0, got " + std::to_string(delay_steps),
                        "delay_steps");
        check_vector(x0, 2 * chain.dof(), "simulate", "x0");
        const int n = chain.dof(), m = surface.count();
        const VecX initial = initial_torque ? *initial_torque : VecX(VecX::Zero(n));
        check_vector(initial, n, "simulate", "initial_torque");
        // The policy's parts: one, or two switched at a step.
        const NativeSwitchedPolicy* sw =
            nb::isinstance<NativeSwitchedPolicy>(policy) ? nb::inst_ptr<NativeSwitchedPolicy>(policy) : nullptr;
        LeafSpec first = sw ? leaf_of(sw->first, n, m, "policy.first") : leaf_of(policy, n, m, "policy");
        LeafSpec second = sw ? leaf_of(sw->second, n, m, "policy.second") : LeafSpec{};
        second.step_offset = sw ? sw->second_offset : 0;
        const bool any_python = first.is_python() || (sw && second.is_python());
        // A native part made with engine="dynamic" asks for the run-time-sized engine.
        const bool fixed = n == 3 && m == 1 && engine == "auto" && first.has_fixed() && (!sw || second.has_fixed());
        auto policy_at = [&](auto size) {
          constexpr int N = decltype(size)::value;
          EnginePolicy<N> p;
          if (sw)
            p.switched.emplace(first.at<N>(n), second.at<N>(n), sw->k_switch, sw->first_id, sw->second_id);
          else
            p.single = first.at<N>(n);
          return p;
        };
        // With a delay the command of step k - delay_steps acts at step k (sim/delayed_policy.hpp).
        auto run = [&](const auto& sim, auto&& wrapped, auto initial_fixed) {
          using Initial = decltype(initial_fixed);
          // A native policy runs without the GIL (threads running simulate() then scale).
          std::optional<nb::gil_scoped_release> release;
          if (!any_python) release.emplace();
          if (delay_steps == 0) return to_result(sim.simulate(x0, wrapped), n, m);
          auto delayed = make_delayed<Initial::RowsAtCompileTime>(wrapped, delay_steps, initial_fixed);
          return to_result(sim.simulate(x0, delayed), n, m);
        };
        if (fixed) {
          const Sim3 sim(Chain<3>(chain.params()), Constraint<1>(surface.jacobian(), surface.offset()), settings);
          return run(sim, policy_at(std::integral_constant<int, 3>{}), Vec<3>(initial));
        }
        const SimX sim(chain, surface, settings);
        return run(sim, policy_at(std::integral_constant<int, Dynamic>{}), initial);
      },
      nb::arg("chain"), nb::arg("surface"), nb::arg("x0"), nb::arg("policy"), nb::arg("settings") = SimSettings(),
      nb::arg("engine") = "auto", nb::arg("delay_steps") = 0, nb::arg("initial_torque") = nb::none(),
      "Hybrid free/contact simulation from x0 = (theta, thetadot) under policy(x, t, k) -> tau or "
      "(tau, controller_id), called every dt with a zero-order hold. Returns a SimResult.\n"
      "policy: a Python callable, or a native policy (IlqrPolicy, ConstrainedLqController, or a SwitchedPolicy of "
      "them), which runs in C++ with no Python call per step (and without the GIL); a native policy of the wrong "
      "size raises InvalidArgument (field 'policy'). A native law alone tags its torque with controller id 0.\n"
      "engine: 'auto' (the fixed-size engine for a 3-link chain on one surface, the run-time-sized one "
      "otherwise) or 'dynamic' (the run-time-sized one always: for comparisons and benchmarks).\n"
      "delay_steps: a transport delay on the command, in control periods: the policy still sees the state at "
      "step k, but its command acts at step k + delay_steps; until the first one arrives the joints get "
      "initial_torque (n,; default zero) with controller id -1.");

  m.def(
      "apply_impact",
      [](const Chain<Dynamic>& chain, const Constraint<Dynamic>& surface, const VecX& theta, const VecX& thetadot,
         double restitution) {
        check_vector(theta, chain.dof(), "apply_impact", "theta");
        check_vector(thetadot, chain.dof(), "apply_impact", "thetadot");
        detail::require(restitution >= 0 && restitution <= 1,
                        "apply_impact: restitution must be in [0, 1], got " + detail::fmt(restitution));
        const auto r = apply_impact(chain, surface, theta, thetadot, restitution);
        if (!r.ok) throw NumericalError("apply_impact: J_Phi M^-1 J_Phi^T is singular at this posture");
        return std::make_tuple(VecX(r.thetadot), VecX(r.impulse), r.energy_loss);
      },
      nb::arg("chain"), nb::arg("surface"), nb::arg("theta"), nb::arg("thetadot"), nb::arg("restitution") = 0.0,
      "Impact law: (thetadot+, impulse P [N s], energy loss [J]) with J_Phi thetadot+ = -e J_Phi thetadot-.");

  m.def("switch_step", &switch_step, nb::arg("t_switch"), nb::arg("dt"),
        "The first control step k with k dt >= t_switch.");
}

}  // namespace finger_lq::python
