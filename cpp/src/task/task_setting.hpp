#pragma once
// What every stage of run_task reads (the finger, the two surfaces, the task's step indices), and
// the progress reports the stages make.
#include <exception>
#include <string>

#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "finger_lq/task_config.hpp"
#include "finger_lq/task_result.hpp"

namespace finger_lq::detail {

template <int N>
struct TaskSetting {
  explicit TaskSetting(const TaskConfig& c)
      : cfg(c),
        n(c.dof()),
        chain(c.chain),
        surface(Constraint<1>::line(c.surface_normal, c.surface_offset)),
        real_surface(
            Constraint<1>::line(c.surface_normal, c.surface_offset + c.surface_shift * c.surface_normal.norm())),
        k_contact(c.step_of(c.t_contact)),
        k_switch(c.step_of(c.t_switch)),
        steps(c.steps_total()) {}

  //! The start state (theta_start, thetadot_start) (2n).
  Vec<state_dim(N)> x_start() const {
    Vec<state_dim(N)> x(2 * n);
    x << cfg.theta_start, cfg.thetadot_start;
    return x;
  }

  const TaskConfig& cfg;
  int n;
  Chain<N> chain;
  Constraint<1> surface;           //!< the modelled surface: the designs use it
  Constraint<1> real_surface;      //!< the one the simulated fingertip meets: shifted by surface_shift along its normal
  int k_contact, k_switch, steps;  //!< steps of t_contact, t_switch, t_final
};

//! The caller's progress callback, for the stages. What the callback throws (Python's Ctrl-C) is kept,
//! so that a stage that turns the engine's errors into the user's one can re-throw it unchanged.
class StageReporter {
 public:
  explicit StageReporter(const TaskProgress& progress) : progress_(progress) {}
  void operator()(const char* stage, double fraction) {
    if (!progress_) return;
    try {
      progress_(stage, fraction);
    } catch (...) {
      stopped_ = std::current_exception();
      throw;
    }
  }
  //! Runs `stage`; an engine error (other than a stop from the callback, or running out of memory) becomes
  //! InvalidArgument with `context` first: a valid config the engine cannot serve is the user's input, and
  //! `context` names the keys it comes from (the engine's own message names only its internal quantities).
  template <class Stage>
  auto as_input_error(const char* context, Stage&& stage) -> decltype(stage()) {
    try {
      return stage();
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const InvalidArgument& e) {
      if (stopped_) std::rethrow_exception(stopped_);
      throw InvalidArgument(std::string(context) + e.what(), e.field());
    } catch (const std::exception& e) {
      if (stopped_) std::rethrow_exception(stopped_);
      throw InvalidArgument(std::string(context) + e.what());
    }
  }

 private:
  const TaskProgress& progress_;
  std::exception_ptr stopped_;
};

}  // namespace finger_lq::detail
