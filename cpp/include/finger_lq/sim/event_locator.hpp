#pragma once
//! Locating a sign change of a scalar event function inside one step: the Illinois variant of
//! regula falsi, safeguarded by bisection, on a bracket [a, b] with g(a) < 0 <= g(b).
#include <cmath>

#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! Bracket of an event time: g(lo) < 0 <= g(hi) and hi - lo <= tolerance when converged.
struct EventBracket {
  Scalar lo;       //!< g(lo) < 0
  Scalar hi;       //!< g(hi) >= 0: the reported event time (just past the crossing)
  int iterations;  //!< evaluations of g
  bool converged;  //!< hi - lo <= tolerance (or g(hi) == 0 exactly)
};

//! Finds the first sign change of g on [a, b] given g(a) = ga < 0 <= g(b) = gb, to a bracket no
//! wider than `tolerance`. Illinois steps (superlinear), with a bisection step whenever an
//! Illinois step fails to halve the bracket, so the bracket shrinks at least as fast as
//! bisection every two evaluations. `g` is called as g(s) -> Scalar, allocation-free itself.
template <class G>
EventBracket locate_event(G&& g, Scalar a, Scalar ga, Scalar b, Scalar gb, Scalar tolerance, int max_iterations) {
  EventBracket r{a, b, 0, false};
  int side = 0;               // end moved last time (-1: lo, +1: hi), for the Illinois halving
  Scalar width_1 = INFINITY;  // bracket width one iteration ago
  Scalar width_2 = INFINITY;  // ... and two iterations ago
  while (gb != 0 && r.hi - r.lo > tolerance && r.iterations < max_iterations) {
    const Scalar width = r.hi - r.lo;
    Scalar s = r.hi - gb * width / (gb - ga);  // regula falsi point
    // Safeguard: bisect when the secant point is not inside the open bracket, or when the
    // bracket did not halve over the last two iterations.
    const bool bisect = !(s > r.lo && s < r.hi) || width > Scalar(0.5) * width_2;
    width_2 = width_1;
    width_1 = width;
    if (bisect) s = r.lo + Scalar(0.5) * width;
    const Scalar gs = g(s);
    ++r.iterations;
    if (gs >= 0 || !std::isfinite(gs)) {  // a non-finite g shrinks towards lo, where g was finite
      r.hi = s;
      gb = std::isfinite(gs) ? gs : Scalar(1);
      if (side == 1 && !bisect) ga *= Scalar(0.5);  // Illinois: the lo end kept twice in a row
      side = 1;
    } else {
      r.lo = s;
      ga = gs;
      if (side == -1 && !bisect) gb *= Scalar(0.5);
      side = -1;
    }
  }
  r.converged = (r.hi - r.lo <= tolerance) || gb == 0;
  return r;
}

}  // namespace finger_lq
