#pragma once
//! A hybrid simulator of a point contact with Coulomb friction on the surface line
//! (model/point_contact.hpp): free flight, touchdown, sticking, slip, re-stick and lift-off.
//!
//! Modes and their dynamics (the DAE of eqs. 3-5 with the contact force written as rows):
//!   M thetaddot = u - C - G - J^T A^T lambda,   B J thetaddot = target - B Jdot thetadot,
//! solved by the Schur complement (B J M^-1 J^T A^T) lambda = B J thetaddot_free + B Jdot thetadot - target,
//! with the Baumgarte target -2 alpha Phidot - alpha^2 Phi of SimSettings.
//! - Stick: B = A = [n^T; t^T], Phi = B (p - p_c): the fingertip held at the contact point p_c, lambda =
//!   (lambda_n, lambda_t) (m = 2). It sticks while |lambda_t| <= mu lambda_n.
//! - Slip: B = n^T (the fingertip stays on the line), A = (n + s mu t)^T with s = sign of the slip velocity
//!   v_t = t . pdot: the tangential force the fingertip applies, lambda_t = s mu lambda_n, lies on the cone's
//!   edge and the surface's friction on the fingertip, -lambda_t t, opposes the slip (Coulomb).
//! - Free: eq. 1.
//! Events, each located inside its RK4 substep by locate_event (SimSettings::event_tolerance) on the RK4
//! step of length s from the substep's start, as the line's touchdown is in hybrid_simulator.hpp:
//! - touchdown (Free, Phi = n . p - offset crossing 0): the sticking impact, the plastic impulse of the
//!   pinned fingertip P = (B J M^-1 J^T B^T)^-1 B J thetadot- (impact.hpp with m = 2), which stops both
//!   velocity components; if it lies in the cone (|P_t| <= mu P_n) the contact sticks at the touchdown
//!   point, else the fingertip slides: the impulse P_n (n + s mu t) with s = sign(P_t) stops the normal
//!   velocity only, and the contact slips;
//! - slip (Stick, g = |lambda_t| - mu lambda_n crossing 0): slides towards s = sign(lambda_t), the side the
//!   fingertip pushes to;
//! - re-stick (Slip, g = -s v_t crossing 0: the slide stops): sticks at the point reached if the sticking
//!   force there lies in the cone, else slides back (s = -s);
//! - lift-off (Stick or Slip, unilateral only, g = -lambda_n crossing 0): free flight.
//! A transition whose condition already holds at a substep's start (a new torque at a control instant,
//! a re-stick that the next substep leaves) happens there, with bracket 0.
//! After every contact substep the posture is projected onto the mode's constraints (Gauss-Newton,
//! mass-weighted) and the velocity onto B J thetadot = 0, as SimSettings::project does for the line.
//!
//! The step loop makes no heap allocation: the output is sized before it (prepare), the events vector
//! reserved (a full one stops the run with TooManyEvents), no Constraint is built inside it. For N = Dynamic
//! its temporaries and the records (FrictionSample, FrictionEvent: JointVec) are bounded (fwd.hpp), so a
//! step allocates nothing either, free, sticking, sliding or recording an event.
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/integrators.hpp"
#include "finger_lq/model/point_contact.hpp"
#include "finger_lq/sim/command.hpp"
#include "finger_lq/sim/event_locator.hpp"
#include "finger_lq/sim/sim_settings.hpp"
#include "finger_lq/sim/sim_status.hpp"

namespace finger_lq {

//! The contact mode of the point contact.
enum class ContactMode : int {
  Free = 0,   //!< no contact
  Stick = 1,  //!< held at the contact point, force inside the cone
  Slip = 2,   //!< sliding along the surface, force on the cone's edge
};

inline const char* to_string(ContactMode m) {
  return m == ContactMode::Free ? "free" : (m == ContactMode::Stick ? "stick" : "slip");
}

enum class FrictionEventKind : int {
  Touchdown = 0,  //!< free -> stick or slip (with the impact)
  Slip = 1,       //!< stick -> slip: the force left the cone
  Stick = 2,      //!< slip -> stick: the slide stopped with the sticking force inside the cone
  Reverse = 3,    //!< slip -> slip the other way: the slide stopped, the sticking force outside the cone
  Liftoff = 4,    //!< stick or slip -> free (unilateral): lambda_n reached 0
};

inline const char* to_string(FrictionEventKind k) {
  switch (k) {
    case FrictionEventKind::Touchdown:
      return "touchdown";
    case FrictionEventKind::Slip:
      return "slip";
    case FrictionEventKind::Stick:
      return "stick";
    case FrictionEventKind::Reverse:
      return "reverse";
    case FrictionEventKind::Liftoff:
      return "liftoff";
  }
  return "unknown";
}

//! One recorded instant. Preset to NaN (ids to -1) until written.
template <int N>
struct FrictionSample {
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar t = nan;                            //!< time [s]
  int step = -1;                             //!< control interval k
  ContactMode mode = ContactMode::Free;      //!< mode from t on
  int controller = -1;                       //!< id of the controller whose torque is applied
  JointVec<N> theta;                         //!< [rad] (n)
  JointVec<N> thetadot;                      //!< [rad/s] (n)
  JointVec<N> tau;                           //!< torque held from t on [N m] (n)
  Vec2 lambda = Vec2::Constant(nan);         //!< (lambda_n, lambda_t) [N]: the force in the surface frame; 0 when free
  Vec2 force = Vec2::Constant(nan);          //!< lambda_n n + lambda_t t: the force the fingertip applies [N]
  Vec2 tip = Vec2::Constant(nan);            //!< fingertip [m]
  Vec2 tip_velocity = Vec2::Constant(nan);   //!< [m/s]
  Scalar phi = nan;                          //!< n . p - offset [m]; < 0 free side
  Vec2 contact_point = Vec2::Constant(nan);  //!< p_c while sticking [m], NaN otherwise
  bool pulling = false;                      //!< in contact with lambda_n < 0 (bilateral only)
};

//! One event, located to SimSettings::event_tolerance.
template <int N>
struct FrictionEvent {
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  FrictionEventKind kind = FrictionEventKind::Touchdown;
  Scalar t = nan;        //!< [s]
  Scalar bracket = nan;  //!< width of the event time's final bracket [s] (0: at a substep start)
  int step = -1;         //!< control interval containing it
  ContactMode before = ContactMode::Free, after = ContactMode::Free;
  Vec2 impulse = Vec2::Zero();              //!< touchdown: (P_n, P_t) [N s]; 0 otherwise
  Vec2 lambda = Vec2::Constant(nan);        //!< (lambda_n, lambda_t) just before the event [N] (touchdown: 0)
  Vec2 tip = Vec2::Constant(nan);           //!< fingertip at the event [m]
  Vec2 tip_velocity = Vec2::Constant(nan);  //!< just after the event [m/s]
  JointVec<N> theta;                        //!< posture at the event [rad] (n)
  JointVec<N> thetadot_before;              //!< [rad/s] (n)
  JointVec<N> thetadot_after;               //!< [rad/s] (n): after the impact (touchdown), else the same
};

//! The simulator's state at a control instant.
template <int N>
struct FrictionState {
  int k = 0;
  Vec<state_dim(N)> x;  //!< (theta, thetadot) (2n)
  ContactMode mode = ContactMode::Free;
  Vec2 point = Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());  //!< contact point p_c (Stick)
  Scalar slip_sign = 0;  //!< s (Slip): +1 sliding along t, -1 against it
};

//! A whole run.
template <int N>
struct FrictionTrajectory {
  std::vector<FrictionSample<N>> samples;  //!< K + 1 control instants
  std::vector<FrictionEvent<N>> events;    //!< in time order (capacity: SimSettings::max_events)
  SimStatus status = SimStatus::Ok;
  int steps_completed = 0;
  int count(FrictionEventKind k) const {
    int c = 0;
    for (const auto& e : events) c += e.kind == k;
    return c;
  }
};

//! Free flight, touchdown and a sticking/slipping point contact of Chain<N> on the line `surface`
//! (Constraint<1>: normal n, offset) with friction coefficient mu >= 0. Plastic impacts only.
template <int N>
class FrictionSimulator {
 public:
  static constexpr int S = state_dim(N);
  using VecN = Vec<N>;
  using VecS = Vec<S>;
  using State = FrictionState<N>;
  using SampleT = FrictionSample<N>;
  using Events = std::vector<FrictionEvent<N>>;
  using TrajectoryT = FrictionTrajectory<N>;
  // The step's temporaries: VecN, VecS, Mat<...> themselves for a fixed N, bounded for N = Dynamic.
  using WVecN = JointVec<N>;
  using WVecS = StateVec<N>;

  //! Validates the settings (InvalidArgument names the field): mu >= 0 finite, restitution 0.
  FrictionSimulator(const Chain<N>& chain, const Constraint<1>& surface, Scalar mu,
                    const SimSettings& settings = SimSettings());

  const Chain<N>& chain() const { return chain_; }
  Scalar mu() const { return mu_; }
  const SimSettings& settings() const { return settings_; }
  int steps() const { return settings_.steps(); }
  int dof() const { return chain_.dof(); }
  const Vec2& normal() const { return n_; }
  const Vec2& tangent() const { return t_; }

  //! A free start (Phi(x0) < 0), or with start_in_contact a sticking start at the fingertip's own point
  //! (|Phi| <= start_contact_tolerance; x0 projected onto the line and its velocity stopped).
  State initial_state(const no_deduce<VecS>& x0) const;

  //! Sizes `out` (K + 1 samples, max_events events). Allocates.
  void prepare(TrajectoryT& out) const {
    out.samples.assign(static_cast<std::size_t>(steps() + 1), SampleT());
    for (auto& s : out.samples) {
      s.theta.setConstant(dof(), SampleT::nan);
      s.thetadot.setConstant(dof(), SampleT::nan);
      s.tau.setConstant(dof(), SampleT::nan);
    }
    out.events.clear();
    out.events.reserve(static_cast<std::size_t>(settings_.max_events));
  }

  //! Integrates one control period with `tau` held, handling every event inside it. Allocation-free.
  SimStatus step(State& st, const no_deduce<VecN>& tau, int controller, Events& events) const noexcept;

  //! The sample of `st` with torque `tau` from now on. Allocation-free; false if the contact is singular.
  bool sample(const State& st, const no_deduce<VecN>& tau, int controller, SampleT& out) const noexcept {
    return fill_sample(st.k * settings_.dt, st, tau, controller, out);
  }

  //! The contact force (lambda_n, lambda_t) of the mode of `st` under `tau` [N] (0 when free); false if singular.
  bool contact_force(const State& st, const no_deduce<VecN>& tau, Vec2& lambda) const noexcept;

  //! Simulates from x0 to t_final under policy(x, t, k) -> Vec<N> or Command<N>, into a prepared `out`.
  template <class Policy>
  SimStatus run(const no_deduce<VecS>& x0, Policy&& policy, TrajectoryT& out) const {
    if (static_cast<int>(out.samples.size()) != steps() + 1)
      throw InvalidArgument("FrictionSimulator::run: the trajectory must be prepared (call prepare)");
    State st = initial_state(x0);
    out.status = SimStatus::Ok;
    out.events.clear();
    out.steps_completed = 0;
    VecN tau = VecN::Zero(dof());
    int controller = -1;
    for (int k = 0; k < steps(); ++k) {
      using R = std::decay_t<decltype(policy(st.x, k * settings_.dt, k))>;
      if constexpr (detail::is_command<R>::value) {
        const R c = policy(st.x, k * settings_.dt, k);
        tau = c.tau;
        controller = c.controller;
      } else {
        tau = policy(st.x, k * settings_.dt, k);
        controller = 0;
      }
      detail::require_size(tau.size(), dof(), "FrictionSimulator::run", "policy torque");
      // The torque acts from this instant: a transition it causes at once is applied before the sample.
      SimStatus status =
          tau.allFinite() ? settle(st, st.k * settings_.dt, tau, out.events) : SimStatus::NonFiniteTorque;
      fill_sample(k * settings_.dt, st, tau, controller, out.samples[static_cast<std::size_t>(k)]);
      if (status == SimStatus::Ok) status = step(st, tau, controller, out.events);
      if (status != SimStatus::Ok) {
        out.status = status;
        return status;
      }
      out.steps_completed = k + 1;
    }
    fill_sample(steps() * settings_.dt, st, tau, controller, out.samples.back());
    return out.status;
  }

 private:
  static constexpr int kMaxEventsPerSubstep = 16;
  // Mat<2, N>, Mat<N, 2> and Eigen::LLT<Mat<N, N>> (of M(theta)) for a fixed N, bounded for N = Dynamic.
  using Mat2N = typename Chain<N>::Mat2N;
  using MatN2 = BoundedMat<N, 2, max_joints(N), 2>;
  using Llt = Eigen::LLT<typename Chain<N>::MatN>;
  // The `tau` of the private functions is always the caller's own VecN (step's, run's), never a temporary.

  bool unilateral() const { return settings_.contact_model == ContactModel::Unilateral; }
  Scalar phi_of(const VecIn<S>& x) const { return n_.dot(chain_.fingertip(WVecN(x.head(dof())))) - offset_; }

  //! xdot and lambda of the mode (point, s) at x under tau; false if the DAE is singular.
  bool xdot_of(ContactMode mode, const Vec2& point, Scalar s, const VecIn<S>& x, const VecN& tau, WVecS& xdot,
               Vec2& lambda) const noexcept;
  bool rk4(ContactMode mode, const Vec2& point, Scalar s, const WVecS& x, const VecN& tau, Scalar H,
           WVecS& x1) const noexcept;
  //! Projects x onto the mode's constraints (position, then velocity); false if it fails.
  bool project(ContactMode mode, const Vec2& point, WVecS& x) const noexcept;
  //! The event function at x of the mode (point, s) (< 0: stays in the mode); `which` says which condition
  //! is the largest.
  Scalar event_value(ContactMode mode, const Vec2& point, Scalar s, const VecIn<S>& x, const VecN& tau, int& which,
                     bool& ok) const noexcept;
  Scalar event_value(const State& st, const VecIn<S>& x, const VecN& tau, int& which, bool& ok) const noexcept {
    return event_value(st.mode, st.point, st.slip_sign, x, tau, which, ok);
  }
  //! Applies the transitions whose conditions hold at the state's own instant t (bracket 0).
  SimStatus settle(State& st, Scalar t, const VecN& tau, Events& events) const noexcept;
  //! The transition `which` (event_value's) at st, time t.
  SimStatus transition(State& st, int which, Scalar t, Scalar bracket, const VecN& tau, Events& events) const noexcept;
  SimStatus substep(State& st, Scalar& t, Scalar tb, const VecN& tau, Events& events) const noexcept;
  SimStatus touchdown(State& st, Scalar t, Scalar bracket, Events& events) const noexcept;
  bool push(Events& events, const FrictionEvent<N>& ev) const noexcept {
    if (events.size() >= events.capacity()) return false;
    events.push_back(ev);  // within capacity: no allocation (the event's vectors are bounded for N = Dynamic)
    return true;
  }
  bool fill_sample(Scalar t, const State& st, const VecN& tau, int controller, SampleT& s) const noexcept;

  Chain<N> chain_;
  Vec2 n_, t_;  // unit normal and tangent of the surface frame
  Scalar offset_;
  Scalar mu_;
  SimSettings settings_;
};

// ------------------------------------------------------------------ member definitions

template <int N>
FrictionSimulator<N>::FrictionSimulator(const Chain<N>& chain, const Constraint<1>& surface, Scalar mu,
                                        const SimSettings& settings)
    : chain_(chain), mu_(mu), settings_(settings) {
  settings_.validate();
  detail::require(std::isfinite(mu) && mu >= 0, "FrictionSimulator: mu must be finite and >= 0, got " + detail::fmt(mu),
                  "mu");
  detail::require(settings_.restitution == 0,
                  "FrictionSimulator: only plastic impacts (restitution 0), got " + detail::fmt(settings_.restitution),
                  "restitution");
  const Scalar len = surface.jacobian().row(0).norm();
  n_ = surface.jacobian().row(0).transpose() / len;  // Constraint::line normalises already; again for a general one
  offset_ = surface.offset()[0] / len;
  t_ = surface_tangent(n_);
}

template <int N>
auto FrictionSimulator<N>::initial_state(const no_deduce<VecS>& x0) const -> State {
  detail::require_size(x0.size(), 2 * dof(), "FrictionSimulator", "x0");
  detail::require_finite(x0, "FrictionSimulator", "x0");
  State st;
  st.x = x0;
  const Scalar phi = phi_of(st.x);
  if (!settings_.start_in_contact) {
    if (!(phi < 0))
      throw InvalidArgument("FrictionSimulator: x0 puts the fingertip on or through the surface (Phi = " +
                            detail::fmt(phi) + " m); a free start needs Phi < 0 (or set start_in_contact)");
    return st;
  }
  if (!(std::abs(phi) <= settings_.start_contact_tolerance))
    throw InvalidArgument("FrictionSimulator: start_in_contact needs |Phi(x0)| <= start_contact_tolerance, got " +
                          detail::fmt(phi) + " m");
  // Onto the line first, then held where the fingertip is.
  WVecS x = st.x;
  const Vec2 p = chain_.fingertip(WVecN(x.head(dof())));
  if (!project(ContactMode::Slip, p, x))
    throw InvalidArgument("FrictionSimulator: x0 could not be projected onto the surface");
  st.point = chain_.fingertip(WVecN(x.head(dof())));
  if (!project(ContactMode::Stick, st.point, x))
    throw InvalidArgument("FrictionSimulator: x0 could not be held at its contact point (singular J)");
  st.x = x;
  st.mode = ContactMode::Stick;
  return st;
}

template <int N>
bool FrictionSimulator<N>::xdot_of(ContactMode mode, const Vec2& point, Scalar s, const VecIn<S>& x,
                                   const VecN& tau, WVecS& xdot, Vec2& lambda) const noexcept {
  const int n = dof();
  const WVecN q = x.head(n), qd = x.tail(n);
  const auto trig = chain_.link_trig(q);
  const Llt chol(chain_.mass_matrix(trig));
  const WVecN qdd_free = chol.solve(tau - chain_.nonlinear_effects(trig, qd));
  xdot.resize(2 * n);
  lambda.setZero();
  if (mode == ContactMode::Free) {
    xdot << qd, qdd_free;
    return true;
  }
  const Mat2N J = chain_.jacobian(trig);
  const Vec2 p = chain_.fingertip(trig), pdot = J * qd;
  const Vec2 jdqd = chain_.jacobian_dot_times_velocity(trig, qd);
  const Scalar a = settings_.baumgarte_alpha;
  if (mode == ContactMode::Stick) {
    Mat<2, 2> B;
    B.row(0) = n_.transpose();
    B.row(1) = t_.transpose();
    const Mat2N JB = B * J;
    const MatN2 Y = chol.solve(JB.transpose());  // M^-1 J^T B^T
    const Mat<2, 2> Sc = JB * Y;
    const Scalar det = Sc.determinant();
    if (!(std::abs(det) > 1e-14 * Sc.squaredNorm())) return false;
    const Vec2 phi = B * (p - point), phidot = B * pdot;
    const Vec2 target = -2 * a * phidot - a * a * phi;
    lambda = Sc.inverse() * (JB * qdd_free + B * jdqd - target);
    xdot << qd, qdd_free - Y * lambda;
    return true;
  }
  // Slip: B = n^T, A = (n + s mu t)^T, lambda_t = s mu lambda_n.
  const Vec2 w = n_ + s * mu_ * t_;
  const WVecN JBt = J.transpose() * n_, JAt = J.transpose() * w;
  const WVecN Y = chol.solve(JAt);
  const Scalar Sc = JBt.dot(Y);
  if (!(std::abs(Sc) > 1e-14 * JBt.norm() * Y.norm())) return false;
  const Scalar phi = n_.dot(p) - offset_, phidot = n_.dot(pdot);
  const Scalar target = -2 * a * phidot - a * a * phi;
  const Scalar ln = (JBt.dot(qdd_free) + n_.dot(jdqd) - target) / Sc;
  lambda << ln, s * mu_ * ln;
  xdot << qd, qdd_free - Y * ln;
  return true;
}

template <int N>
bool FrictionSimulator<N>::rk4(ContactMode mode, const Vec2& point, Scalar s, const WVecS& x, const VecN& tau,
                               Scalar H, WVecS& x1) const noexcept {
  bool ok = true;
  x1 = rk4_step(
      [&](const WVecS& y) {
        WVecS f;
        Vec2 l;
        if (!xdot_of(mode, point, s, y, tau, f, l)) {
          ok = false;
          f.setZero(y.size());
        }
        return f;
      },
      x, H);
  return ok && x1.allFinite();
}

template <int N>
bool FrictionSimulator<N>::project(ContactMode mode, const Vec2& point, WVecS& x) const noexcept {
  if (mode == ContactMode::Free) return true;
  const int n = dof();
  const int m = mode == ContactMode::Stick ? 2 : 1;
  Mat<2, 2> B;
  B.row(0) = n_.transpose();
  B.row(1) = t_.transpose();
  Vec2 b(offset_, t_.dot(point));
  if (mode == ContactMode::Stick) b[0] = n_.dot(point);
  WVecN q = x.head(n);
  // Gauss-Newton on B p(theta) = b (rows 0..m-1), the M-weighted least-norm correction (impact.hpp).
  auto solve = [&](const WVecN& qq, const Vec2& rhs, WVecN& dq) {
    const Mat2N J = chain_.jacobian(qq);
    const Llt chol(chain_.mass_matrix(qq));
    if (m == 2) {
      const Mat2N JB = B * J;
      const MatN2 Y = chol.solve(JB.transpose());
      const Mat<2, 2> Sc = JB * Y;
      if (!(std::abs(Sc.determinant()) > 1e-14 * Sc.squaredNorm())) return false;
      dq = Y * (Sc.inverse() * rhs);
    } else {
      const WVecN JBt = J.transpose() * n_;
      const WVecN Y = chol.solve(JBt);
      const Scalar Sc = JBt.dot(Y);
      if (!(Sc > 0)) return false;
      dq = Y * (rhs[0] / Sc);
    }
    return true;
  };
  WVecN dq(n);
  for (int it = 0;; ++it) {
    const Vec2 r = B * chain_.fingertip(q) - b;
    const Scalar res = m == 2 ? r.cwiseAbs().maxCoeff() : std::abs(r[0]);
    if (res <= settings_.projection_tolerance) break;
    if (it >= settings_.projection_max_iterations || !solve(q, r, dq)) return false;
    q -= dq;
  }
  x.head(n) = q;
  // Velocity onto B J thetadot = 0: the plastic impulse of the mode's constraints.
  const Vec2 v = B * (chain_.jacobian(q) * WVecN(x.tail(n)));
  if (!solve(q, v, dq)) return false;
  x.tail(n) -= dq;
  return true;
}

template <int N>
bool FrictionSimulator<N>::contact_force(const State& st, const no_deduce<VecN>& tau, Vec2& lambda) const noexcept {
  WVecS f;
  return xdot_of(st.mode, st.point, st.slip_sign, st.x, tau, f, lambda);
}

// Event conditions, as g < 0 while the mode holds. which: 0 none/phi, 1 slip (stick), 2 stop (slip), 3 lift-off.
template <int N>
Scalar FrictionSimulator<N>::event_value(ContactMode mode, const Vec2& point, Scalar s, const VecIn<S>& x,
                                         const VecN& tau, int& which, bool& ok) const noexcept {
  ok = true;
  which = 0;
  if (mode == ContactMode::Free) return phi_of(x);
  WVecS f;
  Vec2 l;
  if (!xdot_of(mode, point, s, x, tau, f, l)) {
    ok = false;
    return NAN;
  }
  Scalar g = -INFINITY;
  if (mode == ContactMode::Stick) {
    g = std::abs(l[1]) - mu_ * l[0];
    which = 1;
  } else {
    g = -s * t_.dot(chain_.jacobian(WVecN(x.head(dof()))) * WVecN(x.tail(dof())));
    which = 2;
  }
  if (unilateral() && -l[0] > g) {
    g = -l[0];
    which = 3;
  }
  return g;
}

template <int N>
SimStatus FrictionSimulator<N>::transition(State& st, int which, Scalar t, Scalar bracket, const VecN& tau,
                                           Events& events) const noexcept {
  FrictionEvent<N> ev;
  ev.t = t;
  ev.bracket = bracket;
  ev.step = st.k;
  ev.before = st.mode;
  ev.thetadot_before = st.x.tail(dof());
  WVecS f;
  if (!xdot_of(st.mode, st.point, st.slip_sign, st.x, tau, f, ev.lambda)) return SimStatus::SingularConstraint;
  const int n = dof();
  if (which == 3) {  // lift-off
    ev.kind = FrictionEventKind::Liftoff;
    st.mode = ContactMode::Free;
    st.point.setConstant(NAN);
    st.slip_sign = 0;
  } else if (which == 1) {  // the force left the cone: slide the way the fingertip pushes
    ev.kind = FrictionEventKind::Slip;
    st.mode = ContactMode::Slip;
    st.slip_sign = ev.lambda[1] >= 0 ? 1 : -1;
    st.point.setConstant(NAN);
  } else {  // the slide stopped: stick here if the cone holds the sticking force, else slide back
    const Vec2 p = chain_.fingertip(WVecN(st.x.head(n)));
    Vec2 l;
    WVecS xs = st.x;
    bool holds = project(ContactMode::Stick, p, xs) && xdot_of(ContactMode::Stick, p, 0, xs, tau, f, l) &&
                 std::abs(l[1]) <= mu_ * l[0];
    if (holds) {
      ev.kind = FrictionEventKind::Stick;
      st.x = xs;
      st.mode = ContactMode::Stick;
      st.point = p;
      st.slip_sign = 0;
    } else {
      ev.kind = FrictionEventKind::Reverse;
      st.slip_sign = -st.slip_sign;
    }
  }
  ev.after = st.mode;
  ev.theta = st.x.head(n);
  ev.thetadot_after = st.x.tail(n);
  ev.tip = chain_.fingertip(WVecN(st.x.head(n)));
  ev.tip_velocity = chain_.jacobian(WVecN(st.x.head(n))) * WVecN(st.x.tail(n));
  return push(events, ev) ? SimStatus::Ok : SimStatus::TooManyEvents;
}

template <int N>
SimStatus FrictionSimulator<N>::settle(State& st, Scalar t, const VecN& tau, Events& events) const noexcept {
  for (int i = 0; i < kMaxEventsPerSubstep; ++i) {
    if (st.mode == ContactMode::Free) return SimStatus::Ok;
    int which = 0;
    bool ok = true;
    const Scalar g = event_value(st, st.x, tau, which, ok);
    if (!ok) return SimStatus::SingularConstraint;
    // A slide that has just started (or reversed) has v_t = 0 and g = 0: it holds while it accelerates
    // away, so the stop condition only counts once the fingertip moves back (g > 0).
    const bool fires = which == 2 ? g > 0 : (which == 1 ? g > 0 : g >= 0);
    if (!fires) return SimStatus::Ok;
    const SimStatus status = transition(st, which, t, 0, tau, events);
    if (status != SimStatus::Ok) return status;
  }
  return SimStatus::TooManyEvents;
}

template <int N>
SimStatus FrictionSimulator<N>::touchdown(State& st, Scalar t, Scalar bracket, Events& events) const noexcept {
  const int n = dof();
  FrictionEvent<N> ev;
  ev.kind = FrictionEventKind::Touchdown;
  ev.t = t;
  ev.bracket = bracket;
  ev.step = st.k;
  ev.before = ContactMode::Free;
  ev.lambda.setZero();
  // Onto the line (the bracket leaves Phi of order tolerance * Phidot >= 0), keeping the velocity.
  const WVecN qd_minus = st.x.tail(n);
  WVecS xe = st.x;
  if (!project(ContactMode::Slip, Vec2::Zero(), xe)) return SimStatus::ProjectionFailed;
  xe.tail(n) = qd_minus;
  const WVecN q = xe.head(n);
  const Mat2N J = chain_.jacobian(q);
  const Llt chol(chain_.mass_matrix(q));
  Mat<2, 2> B;
  B.row(0) = n_.transpose();
  B.row(1) = t_.transpose();
  // The sticking impact: the plastic impulse that stops both components (impact.hpp with m = 2).
  const Mat2N JB = B * J;
  const MatN2 Y = chol.solve(JB.transpose());
  const Mat<2, 2> Sc = JB * Y;
  if (!(std::abs(Sc.determinant()) > 1e-14 * Sc.squaredNorm())) return SimStatus::SingularConstraint;
  const Vec2 P = Sc.inverse() * (JB * qd_minus);
  if (std::abs(P[1]) <= mu_ * P[0]) {
    xe.tail(n) = qd_minus - Y * P;
    ev.impulse = P;
    st.mode = ContactMode::Stick;
    st.point = chain_.fingertip(q);
    st.slip_sign = 0;
  } else {
    // Sliding impact: the impulse P_n (n + s mu t) on the cone's edge that stops the normal velocity only.
    const Scalar s = P[1] >= 0 ? 1 : -1;
    const WVecN JAt = J.transpose() * (n_ + s * mu_ * t_);
    const WVecN Ya = chol.solve(JAt);
    const Scalar Sn = n_.dot(J * Ya);
    if (!(std::abs(Sn) > 0)) return SimStatus::SingularConstraint;
    const Scalar Pn = n_.dot(J * qd_minus) / Sn;
    xe.tail(n) = qd_minus - Ya * Pn;
    ev.impulse << Pn, s * mu_ * Pn;
    st.mode = ContactMode::Slip;
    st.point.setConstant(NAN);
    st.slip_sign = s;
  }
  st.x = xe;
  ev.after = st.mode;
  ev.theta = q;
  ev.thetadot_before = qd_minus;
  ev.thetadot_after = xe.tail(n);
  ev.tip = chain_.fingertip(q);
  ev.tip_velocity = J * WVecN(xe.tail(n));
  return push(events, ev) ? SimStatus::Ok : SimStatus::TooManyEvents;
}

template <int N>
SimStatus FrictionSimulator<N>::substep(State& st, Scalar& t, Scalar tb, const VecN& tau,
                                        Events& events) const noexcept {
  const Scalar H = tb - t;
  WVecS x1;
  if (!rk4(st.mode, st.point, st.slip_sign, st.x, tau, H, x1)) return SimStatus::NonFiniteState;
  if (st.mode != ContactMode::Free && !project(st.mode, st.point, x1)) return SimStatus::ProjectionFailed;
  int which0 = 0, which1 = 0;
  bool ok0 = true, ok1 = true;
  const Scalar g0 = event_value(st, st.x, tau, which0, ok0), g1 = event_value(st, x1, tau, which1, ok1);
  if (!ok0 || !ok1) return SimStatus::SingularConstraint;
  const bool fires = st.mode == ContactMode::Free ? (g0 < 0 && g1 >= 0) : g1 > 0;
  if (!fires) {
    st.x = x1;
    t = tb;
    return SimStatus::Ok;
  }
  // Locate the first crossing of g on the RK4 step of length s from the substep start (g0 <= 0 here: a
  // condition that held at the start was settled there; a just-started slide has g0 = 0, taken as -0).
  const WVecS x0 = st.x;
  const ContactMode mode0 = st.mode;  // st is not modified before the crossing is located
  const Vec2 point0 = st.point;
  const Scalar sign0 = st.slip_sign;
  auto g = [&](Scalar s) {
    WVecS xs;
    if (!rk4(mode0, point0, sign0, x0, tau, s, xs)) return Scalar(NAN);
    if (mode0 != ContactMode::Free && !project(mode0, point0, xs)) return Scalar(NAN);
    int w = 0;
    bool okk = true;
    const Scalar v = event_value(mode0, point0, sign0, xs, tau, w, okk);
    return okk ? v : Scalar(NAN);
  };
  const Scalar ga = g0 < 0 ? g0 : -std::numeric_limits<Scalar>::min();
  const EventBracket br =
      locate_event(g, Scalar(0), ga, H, g1, settings_.event_tolerance, settings_.event_max_iterations);
  WVecS xe = x1;
  if (br.hi < H) {
    if (!rk4(st.mode, st.point, st.slip_sign, x0, tau, br.hi, xe)) return SimStatus::NonFiniteState;
    if (st.mode != ContactMode::Free && !project(st.mode, st.point, xe)) return SimStatus::ProjectionFailed;
  }
  const Scalar te = br.hi >= H ? tb : t + br.hi;
  st.x = xe;
  t = te;
  if (st.mode == ContactMode::Free) {
    const SimStatus status = touchdown(st, te, br.hi - br.lo, events);
    if (status != SimStatus::Ok) return status;
    return settle(st, te, tau, events);  // e.g. a torque that pulls right after the impact lifts off at once
  }
  int which = 0;
  bool ok = true;
  event_value(st, st.x, tau, which, ok);
  if (!ok) return SimStatus::SingularConstraint;
  const SimStatus status = transition(st, which, te, br.hi - br.lo, tau, events);
  if (status != SimStatus::Ok) return status;
  return settle(st, te, tau, events);
}

template <int N>
SimStatus FrictionSimulator<N>::step(State& st, const no_deduce<VecN>& tau, int /*controller*/,
                                     Events& events) const noexcept {
  if (!tau.allFinite()) return SimStatus::NonFiniteTorque;
  const Scalar h = settings_.substep(), t0 = st.k * settings_.dt;
  SimStatus status = settle(st, t0, tau, events);
  if (status != SimStatus::Ok) return status;
  for (int s = 0; s < settings_.substeps; ++s) {
    const Scalar tb = (s + 1 == settings_.substeps) ? (st.k + 1) * settings_.dt : t0 + (s + 1) * h;
    Scalar t = t0 + s * h;
    int events_here = 0;
    while (t < tb) {
      if (++events_here > kMaxEventsPerSubstep) return SimStatus::TooManyEvents;
      status = substep(st, t, tb, tau, events);
      if (status != SimStatus::Ok) return status;
    }
  }
  ++st.k;
  return SimStatus::Ok;
}

template <int N>
bool FrictionSimulator<N>::fill_sample(Scalar t, const State& st, const VecN& tau, int controller,
                                       SampleT& s) const noexcept {
  const int n = dof();
  const WVecN q = st.x.head(n), qd = st.x.tail(n);
  s.t = t;
  s.step = st.k;
  s.mode = st.mode;
  s.controller = controller;
  s.theta = q;
  s.thetadot = qd;
  s.tau = tau;
  s.tip = chain_.fingertip(q);
  s.tip_velocity = chain_.jacobian(q) * qd;
  s.phi = n_.dot(s.tip) - offset_;
  s.contact_point = st.point;
  WVecS f;
  const bool ok = xdot_of(st.mode, st.point, st.slip_sign, st.x, tau, f, s.lambda);
  if (!ok) s.lambda.setConstant(SampleT::nan);
  s.force = s.lambda[0] * n_ + s.lambda[1] * t_;
  s.pulling = st.mode != ContactMode::Free && ok && s.lambda[0] < 0;
  return ok;
}

#define FINGER_LQ_FRICTION_SIMULATOR_INSTANTIATIONS(EXTERN, N) EXTERN template class FrictionSimulator<N>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_FRICTION_SIMULATOR_INSTANTIATIONS(extern, 3)
FINGER_LQ_FRICTION_SIMULATOR_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
