#pragma once
// run_task's last stage: the time series and the summary's figures from the simulated trajectory.
#include <cmath>
#include <limits>

#include "finger_lq/sim/trajectory.hpp"
#include "series_table.hpp"
#include "task_setting.hpp"

namespace finger_lq::detail {

//! Writes res.columns and res.series (one row per recorded instant, in time order) and the summary's
//! simulation figures. The verdict (TaskOutcome) is run_task's, from these figures.
//! The summary's torque jump at the switch (|tau_k - tau_{k-1}| at k = k_switch) and the rise time of lambda_n (the
//! first grid times in contact at which it reaches 10 % and 90 % of its final value), for any trajectory's samples
//! (the frictionless and the friction simulator's); `in_contact(sample)` says which samples are in contact.
template <int N, class Samples, class InContact>
void record_switch_and_rise(const TaskSetting<N>& s, const Samples& samples, InContact in_contact, TaskSummary& sum) {
  if (s.k_switch >= 1 && s.k_switch <= s.steps)
    sum.torque_jump_at_switch = (samples[static_cast<std::size_t>(s.k_switch)].tau -
                                 samples[static_cast<std::size_t>(s.k_switch - 1)].tau)
                                    .norm();
  if (std::isfinite(sum.final_lambda) && sum.final_lambda > 0) {
    Scalar t10 = TaskSummary::nan, t90 = TaskSummary::nan;
    for (const auto& sample : samples) {
      if (!in_contact(sample)) continue;
      if (std::isnan(t10) && sample.lambda[0] >= 0.1 * sum.final_lambda) t10 = sample.t;
      if (std::isnan(t90) && sample.lambda[0] >= 0.9 * sum.final_lambda) t90 = sample.t;
    }
    sum.lambda_rise_time = t90 - t10;
  }
}

template <int N>
void summarise(const TaskSetting<N>& s, const Trajectory<N, 1>& traj, TaskResult& res) {
  TaskSummary& sum = res.summary;
  sum.sim_status = traj.status;
  res.columns = series_columns<N>(s.n);
  const auto rows = traj.time_ordered();
  res.series.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(res.columns.size()));
  for (std::size_t r = 0; r < rows.size(); ++r)
    fill_series_row(rows[r], s.n, res.series.row(static_cast<Eigen::Index>(r)));

  sum.contact_time = traj.contact_time();
  sum.impact_impulse = traj.impact_impulse();
  if (const auto* e = traj.first(EventKind::Touchdown)) sum.approach_velocity = e->phidot_before[0];
  sum.pulling_samples = traj.pulling_samples;
  sum.first_pull_time = traj.first_pull_time;
  if (traj.status != SimStatus::Ok) return;  // the rest needs the whole run
  const Vec<N> theta0 = s.cfg.theta0;
  const auto& last = traj.samples.back();
  sum.final_posture_error_deg = (last.theta - theta0).cwiseAbs().maxCoeff() * 180 / M_PI;
  if (last.phase == Phase::Contact) sum.final_lambda = last.lambda[0];
  Scalar peak = -std::numeric_limits<Scalar>::infinity();
  for (const auto& sample : traj.samples)
    if (sample.phase == Phase::Contact) peak = std::max(peak, sample.lambda[0]);
  if (std::isfinite(peak)) sum.peak_lambda = peak;
  record_switch_and_rise(s, traj.samples, [](const auto& sample) { return sample.phase == Phase::Contact; }, sum);
}

}  // namespace finger_lq::detail
