#pragma once
//! A discrete event of the hybrid simulation: a touchdown (with its impact) or a liftoff.
#include <limits>

#include "finger_lq/fwd.hpp"
#include "finger_lq/sim/sample.hpp"

namespace finger_lq {

enum class EventKind : int {
  Touchdown = 0,  //!< Phi reached 0 from below: an impact, then contact (or a bounce if e > 0)
  Liftoff = 1,    //!< unilateral contact only: lambda reached 0 from above, free motion resumes
};

inline const char* to_string(EventKind k) { return k == EventKind::Touchdown ? "touchdown" : "liftoff"; }

//! One event, located inside its substep to SimSettings::event_tolerance. Its vectors are bounded
//! (ConstraintVec, Sample's JointVec: fwd.hpp), so recording one into a reserved vector of events
//! allocates nothing, for Dynamic sizes as for fixed ones.
template <int N, int M = 1>
struct ContactEvent {
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();

  EventKind kind = EventKind::Touchdown;
  Scalar t = nan;                  //!< event time [s]
  Scalar bracket = nan;            //!< width of the event time's final bracket [s] (<= event_tolerance; 0 if exact)
  int step = -1;                   //!< control interval k containing the event
  bool bounced = false;            //!< touchdown only: the impact was elastic enough to leave the surface (e > 0)
  ConstraintVec<M> impulse;        //!< P = integral of lambda over the impact [N s] (m); > 0 presses; 0 for a liftoff
  ConstraintVec<M> phidot_before;  //!< J_Phi thetadot- [m/s] (m), normal velocity before the event
  ConstraintVec<M> phidot_after;   //!< J_Phi thetadot+ [m/s] (m), after (= -e phidot_before for a touchdown)
  Scalar energy_loss = nan;        //!< kinetic energy removed by the impact T- - T+ [J] (0 for a liftoff)
  Sample<N, M> before;             //!< the instant just before the event (phase before)
  Sample<N, M> after;              //!< the instant just after (post-impact velocity, phase after)
};

}  // namespace finger_lq
