#pragma once
// The policies that simulate() runs in C++, with no Python call per step (issue 17, item 1): Python's
// IlqrPolicy (the free-phase law u_k - K_k (x - x_k), control/ilqr_policy.hpp), ConstrainedLqController (the
// contact law of eq. 24, control/constrained_lq.hpp) and SwitchedPolicy (one law before a step, another from
// it on: sim/command.hpp's SwitchedPolicy, as the task's simulation stage composes the first two). Each native
// law holds the fixed-size engine's object for n = 3 (m = 1 for the contact law) and the run-time-sized one
// otherwise, chosen at construction: the caller sees one class either way. Both sizes are compiled once, in the
// library (cpp/src/instantiate/ilqr_3.cpp, constrained_lq_3.cpp, ...); this file only holds them.
#include <nanobind/nanobind.h>

#include <optional>
#include <string>
#include <utility>

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/ilqr_policy.hpp"
#include "finger_lq/errors.hpp"

namespace finger_lq::python {

namespace nb = nanobind;

//! "auto" or "dynamic" (the `engine` argument of the classes that pick an engine), else InvalidArgument.
inline bool wants_fixed_engine(const std::string& engine, const char* where) {
  detail::require(engine == "auto" || engine == "dynamic",
                  std::string(where) + ": engine must be 'auto' or 'dynamic', got '" + engine + "'", "engine");
  return engine == "auto";
}

//! Python's IlqrPolicy: exactly one of the two engines' FeedbackPolicy.
struct NativeIlqrPolicy {
  std::optional<FeedbackPolicy<6, 3>> fixed;
  std::optional<FeedbackPolicy<Dynamic, Dynamic>> dynamic;

  template <class F>
  decltype(auto) visit(F&& f) {
    return fixed ? f(*fixed) : f(*dynamic);
  }
  template <class F>
  decltype(auto) visit(F&& f) const {
    return fixed ? f(*fixed) : f(*dynamic);
  }
  int n() const {
    return visit([](const auto& p) { return p.nu(); });
  }
};

//! Python's ConstrainedLqController: exactly one of the two engines' controller.
struct NativeContactController {
  std::optional<ConstrainedLqController<3, 1>> fixed;
  std::optional<ConstrainedLqController<Dynamic, Dynamic>> dynamic;

  template <class F>
  decltype(auto) visit(F&& f) const {
    return fixed ? f(*fixed) : f(*dynamic);
  }
  int n() const {
    return visit([](const auto& c) { return static_cast<int>(c.u0().size()); });
  }
  int m() const {
    return visit([](const auto& c) { return static_cast<int>(c.lambda0().size()); });
  }
};

//! Python's SwitchedPolicy: `first` for steps k < k_switch, `second` from k_switch on (called with step
//! k - second_offset), each an IlqrPolicy, a ConstrainedLqController or a Python callable.
struct NativeSwitchedPolicy {
  nb::object first, second;
  int k_switch = 0;
  int first_id = 0, second_id = 1;
  int second_offset = 0;
};

}  // namespace finger_lq::python
