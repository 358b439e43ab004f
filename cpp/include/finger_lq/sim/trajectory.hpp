#pragma once
//! The output of a hybrid simulation: one sample per control instant, the events, a status.
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "finger_lq/fwd.hpp"
#include "finger_lq/sim/contact_event.hpp"
#include "finger_lq/sim/sample.hpp"
#include "finger_lq/sim/sim_status.hpp"

namespace finger_lq {

//! Samples on the control grid t_k = k dt (k = 0..K) and the events between them. Storage is
//! sized once by `allocate` (HybridSimulator::prepare), so the step loop never allocates.
template <int N, int M = 1>
struct Trajectory {
  SimStatus status = SimStatus::Ok;
  //! K + 1 grid samples: samples[k] at t = k dt with the torque held on [t_k, t_{k+1}); the last
  //! one (k = K, t = t_final) repeats the last torque. Samples after a failure stay NaN.
  std::vector<Sample<N, M>> samples;
  //! Touchdowns and liftoffs in time order (capacity SimSettings::max_events).
  std::vector<ContactEvent<N, M>> events;
  int steps_completed = 0;  //!< control intervals integrated (K when status is Ok)
  int pulling_samples = 0;  //!< grid samples in contact with lambda < 0 (the finger pulls)
  Scalar first_pull_time = std::numeric_limits<Scalar>::quiet_NaN();  //!< t of the first pulling sample [s]

  //! Sizes the storage for `steps` control steps, n joints, m constraints and up to
  //! `max_events` events, and presets every sample to NaN.
  void allocate(int steps, int n, int m, int max_events) {
    status = SimStatus::Ok;
    samples.resize(static_cast<std::size_t>(steps) + 1);
    for (auto& s : samples) s.reset(n, m);
    events.clear();
    events.reserve(static_cast<std::size_t>(max_events));
    steps_completed = 0;
    pulling_samples = 0;
    first_pull_time = std::numeric_limits<Scalar>::quiet_NaN();
  }

  //! The first event of a kind, or nullptr.
  const ContactEvent<N, M>* first(EventKind kind) const {
    for (const auto& e : events)
      if (e.kind == kind) return &e;
    return nullptr;
  }
  //! Time of the first touchdown [s], NaN if none.
  Scalar contact_time() const {
    const auto* e = first(EventKind::Touchdown);
    return e ? e->t : std::numeric_limits<Scalar>::quiet_NaN();
  }
  //! Impulse of the first touchdown [N s] (component 0), NaN if none.
  Scalar impact_impulse() const {
    const auto* e = first(EventKind::Touchdown);
    return e ? e->impulse[0] : std::numeric_limits<Scalar>::quiet_NaN();
  }
  //! Number of events of a kind.
  int count(EventKind kind) const {
    return static_cast<int>(std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; }));
  }

  //! Grid samples and the events' before/after samples merged in time order (the grid sample
  //! first at equal times): the rows of a CSV that shows the contact instant. Allocates.
  std::vector<Sample<N, M>> time_ordered() const {
    std::vector<Sample<N, M>> rows;
    rows.reserve(samples.size() + 2 * events.size());
    std::size_t e = 0;
    for (const auto& s : samples) {
      while (e < events.size() && events[e].t < s.t) {
        rows.push_back(events[e].before);
        rows.push_back(events[e].after);
        ++e;
      }
      if (s.step >= 0) rows.push_back(s);
    }
    for (; e < events.size(); ++e) {
      rows.push_back(events[e].before);
      rows.push_back(events[e].after);
    }
    return rows;
  }

  //! A few lines for a log: status, steps, events, pulling.
  std::string brief_report() const {
    std::ostringstream os;
    os.precision(9);
    os << "simulation: " << to_string(status) << ", " << steps_completed << " of "
       << (samples.empty() ? 0 : samples.size() - 1) << " steps";
    for (const auto& e : events) {
      os << "\n  " << to_string(e.kind) << " at t = " << e.t << " s";
      if (e.kind == EventKind::Touchdown)
        os << ", impulse " << e.impulse.transpose() << " N s, normal velocity " << e.phidot_before.transpose() << " -> "
           << e.phidot_after.transpose() << " m/s" << (e.bounced ? " (bounce)" : "");
    }
    if (pulling_samples > 0)
      os << "\n  pulling (lambda < 0) in " << pulling_samples << " samples from t = " << first_pull_time << " s";
    return os.str();
  }
};

}  // namespace finger_lq
