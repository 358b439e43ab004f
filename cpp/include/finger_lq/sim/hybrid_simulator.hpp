#pragma once
//! The hybrid simulator of the contact transition (paper, section IV): a chain in free motion
//! (eq. 1) until its fingertip reaches the surface, an impact, then constrained motion (the DAE
//! of eqs. 3-5), under a policy evaluated every control period with a zero-order hold.
//!
//! Integration: classical RK4 on `substeps` substeps per control period.
//! - Free phase: RK4 on eq. 6 with tau held. A touchdown (Phi crossing 0 from below between the
//!   ends of a substep) is located inside the substep: the event function is
//!   g(s) = Phi(x(s)), x(s) the RK4 step of length s from the substep start, bracketed by
//!   locate_event to SimSettings::event_tolerance. The reported time is the bracket's upper
//!   end (Phi >= 0 there), the posture is projected onto Phi = 0 (a correction of order
//!   tolerance * |Phidot|) and the impact (impact.hpp) applied. The rest of the substep is
//!   integrated in the new mode from the event state. A crossing that enters and leaves the
//!   surface inside one substep (grazing) is not seen.
//! - Contact phase: every RK4 stage solves the DAE for lambda (contact_dynamics) with the
//!   Baumgarte target Phi_ddot = -2 alpha Phidot - alpha^2 Phi; with `project` (the default)
//!   theta is projected onto Phi = 0 and thetadot onto J_Phi thetadot = 0 after every
//!   substep. Both are documented in SimSettings.
//! - Unilateral contact: lambda < 0 at a control instant (a new torque) is a liftoff at that
//!   instant; lambda crossing 0 inside a substep is located like a touchdown, with
//!   g(s) = -lambda(x(s), tau). Bilateral contact never lifts off; pulling is flagged.
//!
//! The step loop is allocation-free for fixed N and M: the output is sized before it
//! (prepare), the events vector reserved (a full one stops the run with TooManyEvents). For Dynamic
//! sizes its temporaries and the events' records (ContactEvent, Sample: JointVec, ConstraintVec) are
//! bounded (fwd.hpp), so a step allocates nothing either, one that records an event included.
#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/integrators.hpp"
#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/contact_event.hpp"
#include "finger_lq/sim/event_locator.hpp"
#include "finger_lq/sim/impact.hpp"
#include "finger_lq/sim/sample.hpp"
#include "finger_lq/sim/sim_settings.hpp"
#include "finger_lq/sim/sim_status.hpp"
#include "finger_lq/sim/trajectory.hpp"

namespace finger_lq {

//! The simulator's state at a control instant t = k dt.
template <int N>
struct SimState {
  int k = 0;                  //!< control step: the state is at t = k dt
  Vec<state_dim(N)> x;        //!< (theta, thetadot) [rad, rad/s] (2n)
  Phase phase = Phase::Free;  //!< current mode
};

//! Hybrid free/contact simulator of Chain<N> on the surface Constraint<M> (m = 1: a line; a
//! free start and unilateral contact need m = 1, a bilateral start in contact works for any m).
template <int N, int M = 1>
class HybridSimulator {
 public:
  static constexpr int S = state_dim(N);
  using VecN = Vec<N>;
  using VecS = Vec<S>;
  using VecM = Vec<M>;
  using State = SimState<N>;
  using SampleT = Sample<N, M>;
  using Event = ContactEvent<N, M>;
  using Events = std::vector<Event>;
  using TrajectoryT = Trajectory<N, M>;
  // The step's temporaries: VecN, VecS, VecM themselves for fixed sizes, bounded for Dynamic ones.
  using WVecN = JointVec<N>;
  using WVecS = StateVec<N>;
  using WVecM = ConstraintVec<M>;

  //! Validates the settings (InvalidArgument names the field). Copies the chain and surface.
  HybridSimulator(const Chain<N>& chain, const Constraint<M>& surface, const SimSettings& settings = SimSettings());

  const Chain<N>& chain() const { return chain_; }
  const Constraint<M>& surface() const { return surface_; }
  const SimSettings& settings() const { return settings_; }
  //! Number of control steps K = t_final / dt.
  int steps() const { return settings_.steps(); }
  int dof() const { return chain_.dof(); }

  //! The state at t = 0 from x0 = (theta, thetadot). A free start needs Phi(x0) < 0 (m = 1);
  //! with start_in_contact, |Phi(x0)| <= start_contact_tolerance and x0 is projected onto the
  //! surface (Phi = 0, J_Phi thetadot = 0). Throws InvalidArgument otherwise.
  State initial_state(const no_deduce<VecS>& x0) const;

  //! Sizes `out` for this simulator (K + 1 samples, max_events events), all NaN. Allocates.
  void prepare(TrajectoryT& out) const { out.allocate(steps(), dof(), surface_.count(), settings_.max_events); }

  // ------------------------------------------------------------------ the real-time path

  //! Applies what happens at the control instant t = k dt when the torque becomes `tau`: a
  //! unilateral contact that the new torque would pull on lifts off here. Allocation-free.
  SimStatus begin_interval(State& st, const no_deduce<VecN>& tau, int controller, Events& events) const noexcept;

  //! Integrates one control period [k dt, (k+1) dt] with `tau` held, handling every event
  //! inside it (appended to `events`, which must have spare capacity). On success st.k is k+1.
  //! Allocation-free, for Dynamic N, M too (bounded temporaries and events).
  SimStatus integrate_interval(State& st, const no_deduce<VecN>& tau, int controller, Events& events) const noexcept;

  //! begin_interval then integrate_interval: one control period of a fixed-rate loop.
  SimStatus step(State& st, const no_deduce<VecN>& tau, int controller, Events& events) const noexcept {
    const SimStatus status = begin_interval(st, tau, controller, events);
    if (status != SimStatus::Ok) return status;
    return integrate_interval(st, tau, controller, events);
  }

  //! The sample of state `st` at t = k dt with torque `tau` applied from now on. Allocation-free.
  //! Returns false (lambda NaN) if the contact system is singular.
  bool sample(const State& st, const no_deduce<VecN>& tau, int controller, SampleT& out) const noexcept {
    return fill_sample(time_of(st.k), st.k, st.phase, st.x, tau, controller, out);
  }

  // ------------------------------------------------------------------ whole runs

  //! Simulates from x0 to t_final under `policy`, called as policy(x, t, k) at t = k dt for
  //! k = 0..K-1, returning Vec<N> (controller id 0) or Command<N>. `out` must have been
  //! prepared (prepare(out)); the loop itself never allocates for fixed N, M (the policy's own
  //! allocations are its business). Returns out.status. Throws only what initial_state and the
  //! policy throw.
  template <class Policy>
  SimStatus run(const no_deduce<VecS>& x0, Policy&& policy, TrajectoryT& out) const {
    if (static_cast<int>(out.samples.size()) != steps() + 1)
      throw InvalidArgument("HybridSimulator::run: the trajectory must be prepared for " + std::to_string(steps() + 1) +
                            " samples (call prepare), got " + std::to_string(out.samples.size()));
    State st = initial_state(x0);
    for (auto& s : out.samples) s.reset(dof(), surface_.count());  // same sizes: no reallocation
    out.status = SimStatus::Ok;
    out.events.clear();
    out.steps_completed = 0;
    out.pulling_samples = 0;
    out.first_pull_time = std::numeric_limits<Scalar>::quiet_NaN();
    VecN tau = VecN::Zero(dof());
    int controller = -1;
    const int K = steps();
    for (int k = 0; k < K; ++k) {
      call_policy(policy, st.x, time_of(k), k, tau, controller);
      SimStatus status = begin_interval(st, tau, controller, out.events);
      record(st, tau, controller, out);
      if (status == SimStatus::Ok) status = integrate_interval(st, tau, controller, out.events);
      if (status != SimStatus::Ok) {
        out.status = status;
        return status;
      }
      out.steps_completed = k + 1;
    }
    record(st, tau, controller, out);  // t_final: the last torque, still held
    return out.status;
  }

  //! run() into a freshly prepared trajectory.
  template <class Policy>
  TrajectoryT simulate(const no_deduce<VecS>& x0, Policy&& policy) const {
    TrajectoryT out;
    prepare(out);
    run(x0, std::forward<Policy>(policy), out);
    return out;
  }

 private:
  static constexpr int kMaxEventsPerSubstep = 16;  // touchdown, liftoff, ... in one substep: chattering

  bool unilateral() const { return settings_.contact_model == ContactModel::Unilateral; }
  Scalar time_of(int k) const { return k * settings_.dt; }
  template <class X>
  WVecN theta_of(const X& x) const {
    return x.head(dof());
  }
  template <class X>
  WVecN thetadot_of(const X& x) const {
    return x.tail(dof());
  }
  template <class X>
  Scalar phi0(const X& x) const {
    return surface_.value(chain_.fingertip(theta_of(x)))[0];
  }

  template <class Policy>
  void call_policy(Policy& policy, const VecS& x, Scalar t, int k, VecN& tau, int& controller) const {
    using R = std::decay_t<decltype(policy(x, t, k))>;
    if constexpr (detail::is_command<R>::value) {
      const R c = policy(x, t, k);
      detail::require_size(c.tau.size(), dof(), "HybridSimulator::run", "policy torque");
      tau = c.tau;
      controller = c.controller;
    } else {
      tau = policy(x, t, k);  // evaluated into fixed storage (an Eigen expression is fine)
      detail::require_size(tau.size(), dof(), "HybridSimulator::run", "policy torque");
      controller = 0;
    }
  }

  void record(const State& st, const VecN& tau, int controller, TrajectoryT& out) const noexcept;

  //! Free dynamics xdot (eq. 6).
  WVecS free_xdot(const WVecS& x, const VecN& tau) const { return free_dynamics(chain_, x, tau); }

  //! Contact dynamics xdot with the Baumgarte target; false if the DAE is singular.
  bool contact_xdot(const VecIn<S>& x, const VecN& tau, WVecM* lambda, WVecS* xdot) const noexcept;

  WVecS rk4_free(const WVecS& x, const VecN& tau, Scalar H) const {
    return rk4_step([&](const WVecS& y) { return free_xdot(y, tau); }, x, H);
  }

  //! RK4 step of the contact dynamics; false if any stage is singular.
  bool rk4_contact(const WVecS& x, const VecN& tau, Scalar H, WVecS& x1) const noexcept;

  //! Projects x onto Phi = 0 and J_Phi thetadot = 0 (in place); false if it fails. X: VecS or WVecS.
  template <class X>
  bool project_state(X& x) const noexcept;

  bool push(Events& events, const Event& ev) const noexcept {
    if (events.size() >= events.capacity()) return false;
    events.push_back(ev);  // within capacity: no allocation (the event's vectors are bounded for Dynamic sizes)
    return true;
  }

  //! One free substep from t towards tb; on a touchdown stops at the event (t = event time).
  SimStatus free_substep(State& st, Scalar& t, Scalar tb, const VecN& tau, int controller,
                         Events& events) const noexcept;

  //! One contact substep from t towards tb; on a unilateral liftoff stops at the event.
  SimStatus contact_substep(State& st, Scalar& t, Scalar tb, const VecN& tau, int controller,
                            Events& events) const noexcept;

  //! Records a liftoff at st (phase Contact -> Free).
  SimStatus liftoff(State& st, Event& ev, const VecN& tau, int controller, Events& events) const noexcept;

  //! Fills a sample; false if the contact system is singular (lambda NaN then).
  bool fill_sample(Scalar t, int k, Phase phase, const VecIn<S>& x, const VecN& tau, int controller,
                   SampleT& s) const noexcept;

  Chain<N> chain_;
  Constraint<M> surface_;
  SimSettings settings_;
};

// HybridSimulator: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int N, int M>
HybridSimulator<N, M>::HybridSimulator(const Chain<N>& chain, const Constraint<M>& surface, const SimSettings& settings)
    : chain_(chain), surface_(surface), settings_(settings) {
  settings_.validate();
  if (settings_.contact_model == ContactModel::Unilateral)
    detail::require(surface_.count() == 1,
                    "HybridSimulator: unilateral contact needs a single constraint (m = 1), got m = " +
                        std::to_string(surface_.count()));
}

template <int N, int M>
auto HybridSimulator<N, M>::initial_state(const no_deduce<VecS>& x0) const -> State {
  // Checks as `if (!ok) throw`: no message is built on the success path, which stays allocation-free.
  const char* where = "HybridSimulator";
  detail::require_size(x0.size(), 2 * dof(), where, "x0");
  detail::require_finite(x0, where, "x0");
  State st;
  st.k = 0;
  st.x = x0;
  const WVecM phi = surface_.value(chain_.fingertip(theta_of(st.x)));
  if (!settings_.start_in_contact) {
    if (surface_.count() != 1)
      throw InvalidArgument("HybridSimulator: a free start needs a single constraint (m = 1), got m = " +
                            std::to_string(surface_.count()) + " (set start_in_contact to start on the surface)");
    if (!(phi[0] < 0))
      throw InvalidArgument("HybridSimulator: x0 puts the fingertip on or through the surface (Phi = " +
                            detail::fmt(phi[0]) + " m); a free start needs Phi < 0 (or set start_in_contact)");
    st.phase = Phase::Free;
    return st;
  }
  const Scalar err = phi.cwiseAbs().maxCoeff();
  if (!(err <= settings_.start_contact_tolerance))
    throw InvalidArgument("HybridSimulator: start_in_contact needs |Phi(x0)| <= start_contact_tolerance (" +
                          detail::fmt(settings_.start_contact_tolerance) + " m), got " + detail::fmt(err) + " m");
  if (!project_state(st.x))
    throw InvalidArgument(
        "HybridSimulator: x0 could not be projected onto the surface (singular J_Phi or no convergence)");
  st.phase = Phase::Contact;
  return st;
}

template <int N, int M>
auto HybridSimulator<N, M>::begin_interval(State& st, const no_deduce<VecN>& tau, int controller,
                                           Events& events) const noexcept -> SimStatus {
  if (!tau.allFinite()) return SimStatus::NonFiniteTorque;
  if (st.phase == Phase::Contact && unilateral()) {
    WVecM lambda;
    if (!contact_xdot(st.x, tau, &lambda, nullptr)) return SimStatus::SingularConstraint;
    if (lambda.minCoeff() < 0) {
      Event ev;
      ev.kind = EventKind::Liftoff;
      ev.t = time_of(st.k);
      ev.bracket = 0;
      ev.step = st.k;
      return liftoff(st, ev, tau, controller, events);
    }
  }
  return SimStatus::Ok;
}

template <int N, int M>
auto HybridSimulator<N, M>::integrate_interval(State& st, const no_deduce<VecN>& tau, int controller,
                                               Events& events) const noexcept -> SimStatus {
  const Scalar h = settings_.substep();
  const Scalar t0 = time_of(st.k);
  for (int s = 0; s < settings_.substeps; ++s) {
    const Scalar tb = (s + 1 == settings_.substeps) ? time_of(st.k + 1) : t0 + (s + 1) * h;
    Scalar t = t0 + s * h;
    int events_here = 0;
    while (t < tb) {
      if (++events_here > kMaxEventsPerSubstep) return SimStatus::TooManyEvents;
      const SimStatus status = (st.phase == Phase::Free) ? free_substep(st, t, tb, tau, controller, events)
                                                         : contact_substep(st, t, tb, tau, controller, events);
      if (status != SimStatus::Ok) return status;
    }
  }
  ++st.k;
  return SimStatus::Ok;
}

template <int N, int M>
auto HybridSimulator<N, M>::record(const State& st, const VecN& tau, int controller, TrajectoryT& out) const noexcept
    -> void {
  SampleT& s = out.samples[static_cast<std::size_t>(st.k)];
  fill_sample(time_of(st.k), st.k, st.phase, st.x, tau, controller, s);
  if (s.pulling) {
    if (out.pulling_samples == 0) out.first_pull_time = s.t;
    ++out.pulling_samples;
  }
}

template <int N, int M>
auto HybridSimulator<N, M>::contact_xdot(const VecIn<S>& x, const VecN& tau, WVecM* lambda, WVecS* xdot) const noexcept
    -> bool {
  const WVecN q = theta_of(x), qd = thetadot_of(x);
  const Scalar a = settings_.baumgarte_alpha;
  const WVecM phi = surface_.value(chain_.fingertip(q));
  const WVecM phidot = constraint_jacobian(chain_, surface_, q) * qd;
  const WVecM target = -2 * a * phidot - a * a * phi;
  try {
    const auto sol = contact_dynamics(chain_, surface_, x, tau, target);
    if (lambda) *lambda = sol.lambda;
    if (xdot) *xdot = sol.xdot;
    return true;
  } catch (const NumericalError&) {
    return false;
  }
}

template <int N, int M>
auto HybridSimulator<N, M>::rk4_contact(const WVecS& x, const VecN& tau, Scalar H, WVecS& x1) const noexcept
    -> bool {
  bool ok = true;
  x1 = rk4_step(
      [&](const WVecS& y) {
        WVecS f;
        if (!contact_xdot(y, tau, nullptr, &f)) {
          ok = false;
          f.setZero(y.size());
        }
        return f;
      },
      x, H);
  return ok;
}

template <int N, int M>
template <class X>
auto HybridSimulator<N, M>::project_state(X& x) const noexcept -> bool {
  const int n = dof();
  const auto pr = project_onto_surface(chain_, surface_, theta_of(x), settings_.projection_tolerance,
                                       settings_.projection_max_iterations);
  if (!pr.converged) return false;
  const auto im = apply_impact(chain_, surface_, pr.theta, thetadot_of(x), Scalar(0));
  if (!im.ok) return false;
  x.head(n) = pr.theta;
  x.tail(n) = im.thetadot;
  return true;
}

template <int N, int M>
auto HybridSimulator<N, M>::free_substep(State& st, Scalar& t, Scalar tb, const VecN& tau, int controller,
                                         Events& events) const noexcept -> SimStatus {
  const Scalar H = tb - t;
  const WVecS x1 = rk4_free(st.x, tau, H);
  if (!x1.allFinite()) return SimStatus::NonFiniteState;
  const Scalar g0 = phi0(st.x), g1 = phi0(x1);
  if (!(g0 < 0 && g1 >= 0)) {
    st.x = x1;
    t = tb;
    return SimStatus::Ok;
  }
  const WVecS x0 = st.x;
  const EventBracket br = locate_event([&](Scalar s) { return phi0(rk4_free(x0, tau, s)); }, Scalar(0), g0, H, g1,
                                       settings_.event_tolerance, settings_.event_max_iterations);
  Event ev;
  ev.kind = EventKind::Touchdown;
  ev.t = (br.hi >= H) ? tb : t + br.hi;
  ev.bracket = br.hi - br.lo;
  ev.step = st.k;
  WVecS xe = (br.hi >= H) ? x1 : rk4_free(x0, tau, br.hi);
  if (!xe.allFinite()) return SimStatus::NonFiniteState;
  fill_sample(ev.t, st.k, Phase::Free, xe, tau, controller, ev.before);
  // Posture onto Phi = 0 (the bracket leaves Phi of order tolerance * Phidot >= 0), then the impact.
  const int n = dof();
  const auto pr = project_onto_surface(chain_, surface_, theta_of(xe), settings_.projection_tolerance,
                                       settings_.projection_max_iterations);
  if (!pr.converged) return SimStatus::ProjectionFailed;
  xe.head(n) = pr.theta;
  const WVecN qd_minus = thetadot_of(xe);
  const WVecM v_minus = constraint_jacobian(chain_, surface_, pr.theta) * qd_minus;
  const bool bounce = settings_.restitution > 0 && v_minus.maxCoeff() >= settings_.min_bounce_velocity;
  const auto im = apply_impact(chain_, surface_, pr.theta, qd_minus, bounce ? settings_.restitution : Scalar(0));
  if (!im.ok) return SimStatus::SingularConstraint;
  xe.tail(n) = im.thetadot;
  ev.impulse = im.impulse;
  ev.phidot_before = v_minus;
  ev.phidot_after = constraint_jacobian(chain_, surface_, pr.theta) * im.thetadot;
  ev.energy_loss = im.energy_loss;
  ev.bounced = bounce;
  st.x = xe;
  st.phase = bounce ? Phase::Free : Phase::Contact;
  t = ev.t;
  if (!fill_sample(ev.t, st.k, st.phase, st.x, tau, controller, ev.after)) return SimStatus::SingularConstraint;
  if (!push(events, ev)) return SimStatus::TooManyEvents;
  // Unilateral: a torque that pulls right after the impact lifts off at once.
  if (st.phase == Phase::Contact && unilateral() && ev.after.lambda.minCoeff() < 0) {
    Event lo;
    lo.kind = EventKind::Liftoff;
    lo.t = ev.t;
    lo.bracket = 0;
    lo.step = st.k;
    return liftoff(st, lo, tau, controller, events);
  }
  return SimStatus::Ok;
}

template <int N, int M>
auto HybridSimulator<N, M>::contact_substep(State& st, Scalar& t, Scalar tb, const VecN& tau, int controller,
                                            Events& events) const noexcept -> SimStatus {
  const Scalar H = tb - t;
  WVecS x1;
  if (!rk4_contact(st.x, tau, H, x1)) return SimStatus::SingularConstraint;
  if (!x1.allFinite()) return SimStatus::NonFiniteState;
  if (settings_.project && !project_state(x1)) return SimStatus::ProjectionFailed;
  if (unilateral()) {
    WVecM l0, l1;
    if (!contact_xdot(st.x, tau, &l0, nullptr) || !contact_xdot(x1, tau, &l1, nullptr))
      return SimStatus::SingularConstraint;
    if (l1[0] < 0) {
      const WVecS x0 = st.x;
      // g = -lambda: < 0 (pressing) at the substep start, >= 0 (pulling) at the end.
      auto g = [&](Scalar s) {
        WVecS xs;
        WVecM ls;
        if (!rk4_contact(x0, tau, s, xs) || !contact_xdot(xs, tau, &ls, nullptr)) return Scalar(NAN);
        return -ls[0];
      };
      const EventBracket br =
          locate_event(g, Scalar(0), -l0[0], H, -l1[0], settings_.event_tolerance, settings_.event_max_iterations);
      Event ev;
      ev.kind = EventKind::Liftoff;
      ev.t = (br.hi >= H) ? tb : t + br.hi;
      ev.bracket = br.hi - br.lo;
      ev.step = st.k;
      WVecS xe = x1;
      if (br.hi < H) {
        if (!rk4_contact(x0, tau, br.hi, xe)) return SimStatus::SingularConstraint;
        if (settings_.project && !project_state(xe)) return SimStatus::ProjectionFailed;
      }
      st.x = xe;
      t = ev.t;
      return liftoff(st, ev, tau, controller, events);
    }
  }
  st.x = x1;
  t = tb;
  return SimStatus::Ok;
}

template <int N, int M>
auto HybridSimulator<N, M>::liftoff(State& st, Event& ev, const VecN& tau, int controller,
                                    Events& events) const noexcept -> SimStatus {
  if (!fill_sample(ev.t, st.k, Phase::Contact, st.x, tau, controller, ev.before)) return SimStatus::SingularConstraint;
  ev.impulse.setZero(surface_.count());
  ev.phidot_before = ev.before.phidot;
  ev.phidot_after = ev.before.phidot;
  ev.energy_loss = 0;
  st.phase = Phase::Free;
  fill_sample(ev.t, st.k, Phase::Free, st.x, tau, controller, ev.after);
  if (!push(events, ev)) return SimStatus::TooManyEvents;
  return SimStatus::Ok;
}

template <int N, int M>
auto HybridSimulator<N, M>::fill_sample(Scalar t, int k, Phase phase, const VecIn<S>& x, const VecN& tau,
                                        int controller, SampleT& s) const noexcept -> bool {
  const WVecN q = theta_of(x), qd = thetadot_of(x);
  s.t = t;
  s.step = k;
  s.phase = phase;
  s.controller = controller;
  s.theta = q;
  s.thetadot = qd;
  s.tau = tau;
  s.tip = chain_.fingertip(q);
  const auto J = chain_.jacobian(q);
  s.tip_velocity = J * qd;
  s.phi = surface_.value(s.tip);
  s.phidot = surface_.jacobian() * s.tip_velocity;
  bool ok = true;
  if (phase == Phase::Contact) {
    WVecM lambda;
    ok = contact_xdot(x, tau, &lambda, nullptr);
    if (ok)
      s.lambda = lambda;
    else
      s.lambda.setConstant(surface_.count(), std::numeric_limits<Scalar>::quiet_NaN());
  } else {
    s.lambda.setZero(surface_.count());
  }
  s.force = surface_.jacobian().transpose() * s.lambda;  // eq. 5
  s.pulling = phase == Phase::Contact && ok && s.lambda.minCoeff() < 0;
  return ok;
}

// Explicit instantiations for (n, m) = (3, 1), (Dynamic, 1) and (Dynamic, Dynamic), the last for the
// Python bindings: declared extern here, defined once in the library (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_SIMULATOR_INSTANTIATIONS(EXTERN, N, M) EXTERN template class HybridSimulator<N, M>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_SIMULATOR_INSTANTIATIONS(extern, 3, 1)
FINGER_LQ_SIMULATOR_INSTANTIATIONS(extern, Dynamic, 1)
FINGER_LQ_SIMULATOR_INSTANTIATIONS(extern, Dynamic, Dynamic)
#endif

}  // namespace finger_lq
