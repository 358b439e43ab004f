#pragma once
// Receding-horizon re-planning of the free phase (issue 15, item 4; not in the paper): the simulation's free law
// re-solves the plan's iLQR problem from the measured state every free_phase.replan_every control periods.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

#include "finger_lq/control/ilqr.hpp"
#include "free_phase_stage.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! The free phase's law with re-planning, for simulate_tap. At every control step k > 0 that is a multiple of
//! `every` (and before the plan's last step), the problem's solver re-plans its tail from the measured state
//! x_k (IlqrSolver::resolve_from: steps k..N-1 towards the modelled contact at t_contact, a shrinking horizon,
//! warm-started by the current law, at most `iterations` iterations: real-time iteration); between re-plans it
//! applies the latest plan's law u_j - K_j (x - x_j). Until the first re-plan that is the plan's own law, so with
//! no re-plan the run is the paper's. Each re-plan's wall time (steady_clock) goes into a buffer sized here:
//! a step allocates nothing for fixed sizes (test_no_malloc.cpp).
template <int N>
class FreePhaseMpc {
 public:
  static constexpr int NX = state_dim(N);
  using Solver = IlqrSolver<EulerChainModel<N>>;

  //! `solver` holds the plan (plan_free_phase) and must outlive this; its iteration observer is removed (the
  //! re-plans run inside the simulation, which reports its own progress). every >= 1, iterations >= 1.
  FreePhaseMpc(Solver& solver, int every, int iterations)
      : solver_(solver), every_(every), iterations_(iterations), u_(Vec<N>::Zero(solver.nu())) {
    solver_.set_iteration_observer(nullptr);
    const auto due = static_cast<std::size_t>(solver_.horizon() / every_ + 1);  // at most this many re-plans
    seconds_.reserve(due);
    cpu_seconds_.reserve(due);
    rollouts_.reserve(due);
  }
  FreePhaseMpc(const FreePhaseMpc&) = delete;
  FreePhaseMpc& operator=(const FreePhaseMpc&) = delete;

  //! The torque at control step k from the measured state x, re-planning first when k is due.
  const Vec<N>& feedback(const Vec<NX>& x, int k) {
    if (k > 0 && k % every_ == 0 && k < solver_.horizon() && k != last_replan_) replan(x, k);
    const auto& r = solver_.result();
    const int j = std::min(std::max(k, 0), solver_.horizon() - 1);
    u_ = r.u[j];
    u_.noalias() -= r.K[j] * (x - r.x[j]);
    return u_;
  }

  int replans() const { return static_cast<int>(seconds_.size()); }
  int iterations() const { return iterations_total_; }
  int failed() const { return failed_; }
  //! Each re-plan's wall time [s], in order.
  const std::vector<double>& seconds() const { return seconds_; }
  //! Each re-plan's CPU time on its thread [s] (CLOCK_THREAD_CPUTIME_ID): the wall time less any wait for a core.
  const std::vector<double>& cpu_seconds() const { return cpu_seconds_; }
  //! Each re-plan's rollouts over its tail: the warm start's and every line-search trial's.
  const std::vector<int>& rollouts() const { return rollouts_; }

  //! The summary's re-planning fields: the counts, and the p50, p99 and max of the re-plan times (nearest rank).
  void record(TaskSummary& sum) const {
    sum.mpc_replans = replans();
    sum.mpc_replan_iterations = iterations_total_;
    sum.mpc_failed_replans = failed_;
    if (seconds_.empty()) return;
    std::vector<double> sorted = seconds_;
    std::sort(sorted.begin(), sorted.end());
    const auto rank = [&](double p) {
      const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
      return sorted[std::min(sorted.size(), std::max<std::size_t>(i, 1)) - 1];
    };
    sum.time_replan_p50_s = rank(0.5);
    sum.time_replan_p99_s = rank(0.99);
    sum.time_replan_max_s = sorted.back();
  }

 private:
  void replan(const Vec<NX>& x, int k) {
    using clock = std::chrono::steady_clock;
    last_replan_ = k;
    timespec c0{}, c1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    const auto t0 = clock::now();
    const auto& r = solver_.resolve_from(k, x, iterations_);
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    int rollouts = 1;
    for (const auto& it : r.trace) rollouts += it.line_search_trials;
    if (seconds_.size() < seconds_.capacity()) {  // never grows: reserved for every due k
      seconds_.push_back(s);
      cpu_seconds_.push_back(static_cast<double>(c1.tv_sec - c0.tv_sec) +
                             1e-9 * static_cast<double>(c1.tv_nsec - c0.tv_nsec));
      rollouts_.push_back(rollouts);
    }
    iterations_total_ += r.iterations;
    if (r.status == IlqrStatus::NonFinite) ++failed_;  // the previous law stays (resolve_from)
  }

  Solver& solver_;
  int every_, iterations_;
  int last_replan_ = -1;
  int iterations_total_ = 0, failed_ = 0;
  std::vector<double> seconds_, cpu_seconds_;
  std::vector<int> rollouts_;
  Vec<N> u_;
};

}  // namespace finger_lq::detail
