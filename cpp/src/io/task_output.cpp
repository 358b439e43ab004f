#include "io/task_output.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "finger_lq/version.hpp"
#include "io/output_folder.hpp"
#include "io/task_yaml.hpp"

namespace finger_lq::io {
namespace {

// The shortest decimal that reads back as the same double (std::to_chars without a precision: Ryu's shortest
// round trip). Every number is exact on reading, as %.17g's were, and prints as a person would write it
// (0.35, not 0.34999999999999998); series.csv holds ~10^4 numbers, and the shortest form takes about a third
// of %.17g's time (Ryu printf) and a quarter less space.
void append_num(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    return;
  }
  char buf[40];
  const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
  out.append(buf, end);
}
std::string num(double v) {
  std::string s;
  append_num(s, v);
  return s;
}
std::string json_num(double v) { return std::isfinite(v) ? num(v) : "null"; }
std::string json_str(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string table_csv(const std::vector<std::string>& columns, const MatX& data,
                      const std::vector<std::pair<int, std::vector<std::string>>>& labelled) {
  std::string out;
  // ~24 characters a number: one allocation for the whole table (series.csv is ~200 kB), and the numbers
  // appended in place (a 17-digit number is past std::string's short-string buffer: one allocation each).
  out.reserve(static_cast<std::size_t>(data.rows() + 1) * static_cast<std::size_t>(data.cols() + 1) * 24);
  for (std::size_t c = 0; c < columns.size(); ++c) out += (c ? "," : "") + columns[c];
  out += "\n";
  for (Eigen::Index r = 0; r < data.rows(); ++r) {
    for (Eigen::Index c = 0; c < data.cols(); ++c) {
      if (c) out += ",";
      bool done = false;
      for (const auto& [col, names] : labelled) {
        const double v = data(r, c);
        if (col == c && v >= 0 && v < static_cast<double>(names.size())) {
          out += names[static_cast<std::size_t>(v)];
          done = true;
        }
      }
      if (!done) append_num(out, data(r, c));
    }
    out += "\n";
  }
  return out;
}

}  // namespace

std::string series_csv(const TaskResult& r) {
  // phase and controller as words: easier to read, and pandas/numpy parse them as categories.
  return table_csv(r.columns, r.series, {{2, {"free", "contact"}}, {3, {"ilqr", "contact_lq"}}});
}

namespace {
//! The trace's wall-clock columns (their names end in "_s": derivatives_s, backward_s, forward_s):
//! written to timings.json, so that ilqr_trace.csv is the same bytes for the same config.
bool is_timing_column(const std::string& name) {
  return name.size() > 2 && name.compare(name.size() - 2, 2, "_s") == 0;
}
}  // namespace

std::string trace_csv(const TaskResult& r) {
  std::vector<std::string> columns;
  std::vector<Eigen::Index> keep;
  for (std::size_t c = 0; c < r.trace_columns.size(); ++c)
    if (!is_timing_column(r.trace_columns[c])) {
      columns.push_back(r.trace_columns[c]);
      keep.push_back(static_cast<Eigen::Index>(c));
    }
  MatX kept(r.ilqr_trace.rows(), static_cast<Eigen::Index>(keep.size()));
  for (std::size_t j = 0; j < keep.size(); ++j) kept.col(static_cast<Eigen::Index>(j)) = r.ilqr_trace.col(keep[j]);
  return table_csv(columns, kept, {});
}

std::string timings_json(const TaskResult& r) {
  const TaskSummary& s = r.summary;
  std::ostringstream o;
  o << "{\n";
  o << "  \"note\": \"wall-clock times of this run on this machine: the one output file that differs between runs of "
       "the same config\",\n";
  o << "  \"stages_s\": {\"contact_design\": " << json_num(s.time_design_s) << ", \"ilqr\": " << json_num(s.time_ilqr_s)
    << ", \"simulation\": " << json_num(s.time_simulation_s) << ", \"total\": " << json_num(s.time_total_s) << "},\n";
  o << "  \"touchdown_design_s\": " << json_num(s.time_touchdown_design_s) << ",\n";
  // The free phase's re-plans (free_phase.replan_every > 0; nulls otherwise): their wall time, beside the period.
  o << "  \"replan_s\": {\"count\": " << s.mpc_replans << ", \"p50\": " << json_num(s.time_replan_p50_s)
    << ", \"p99\": " << json_num(s.time_replan_p99_s) << ", \"max\": " << json_num(s.time_replan_max_s)
    << ", \"control_period\": " << json_num(r.config.dt) << "},\n";
  o << "  \"ilqr_iterations_s\": {";
  bool first = true;
  for (std::size_t c = 0; c < r.trace_columns.size(); ++c) {
    if (!is_timing_column(r.trace_columns[c])) continue;
    o << (first ? "" : ", ") << json_str(r.trace_columns[c]) << ": [";
    for (Eigen::Index i = 0; i < r.ilqr_trace.rows(); ++i)
      o << (i ? ", " : "") << json_num(r.ilqr_trace(i, static_cast<Eigen::Index>(c)));
    o << "]";
    first = false;
  }
  o << "}\n}\n";
  return o.str();
}

namespace {
//! [2, 3] for the summary's lists of whole numbers.
std::string int_list(const std::vector<int>& v) {
  std::string o = "[";
  for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + std::to_string(v[i]);
  return o + "]";
}
}  // namespace

std::string summary_json(const TaskResult& r) {
  const TaskSummary& s = r.summary;
  std::ostringstream o;
  o << "{\n";
  o << "  \"finger_lq_version\": " << json_str(version) << ",\n";
  o << "  \"ok\": " << (r.ok() ? "true" : "false") << ",\n";
  o << "  \"free_phase\": {\"status\": " << json_str(to_string(s.ilqr_status))
    << ", \"converged\": " << (s.ilqr_converged() ? "true" : "false") << ", \"iterations\": " << s.ilqr_iterations
    << ", \"cost\": " << json_num(s.ilqr_cost) << ", \"relative_gradient\": " << json_num(s.ilqr_relative_gradient)
    << ", \"plan_max_phi_m\": " << json_num(s.plan_max_phi);
  // Only with the augmented Lagrangian: the penalty's summary stays as it was.
  if (std::isfinite(s.plan_max_clearance_violation))
    o << ", \"plan_max_clearance_violation_m\": " << json_num(s.plan_max_clearance_violation)
      << ", \"clearance_updates\": " << s.clearance_updates
      << ", \"clearance_inner_solves\": " << s.clearance_inner_solves;
  o << "},\n";
  // Only with re-planning, so that the paper's summary.json keeps its bytes; the re-plans' wall times are in
  // timings.json ("replan_s"), the one file that differs between runs of the same config.
  if (r.config.free_replan_every > 0)
    o << "  \"free_phase_mpc\": {\"replan_every\": " << r.config.free_replan_every
      << ", \"replan_iterations\": " << r.config.free_replan_iterations << ", \"replans\": " << s.mpc_replans
      << ", \"iterations\": " << s.mpc_replan_iterations << ", \"failed_replans\": " << s.mpc_failed_replans
      << "},\n";
  o << "  \"contact_design\": {\"theta0_deg\": [";
  for (Eigen::Index i = 0; i < s.theta0_used.size(); ++i)
    o << (i ? ", " : "") << json_num(s.theta0_used[i] * 180 / M_PI);
  o << "], \"theta0_source\": " << json_str(to_string(s.theta0_source))
    << ", \"theta0_phi_m\": " << json_num(s.theta0_phi) << ", \"reduced_state_size\": " << s.reduced_dim
    << ", \"relative_degree_sigma\": " << int_list(s.relative_degree_sigma)
    << ", \"relative_degree_r\": " << int_list(s.relative_degree_r)
    << ", \"horizon_steps\": " << s.contact_horizon_steps
    << ", \"lambda_ref_N\": " << (r.config.lambda_ref ? json_num(*r.config.lambda_ref) : "null")
    << ", \"discretisation\": " << json_str(to_string(r.config.contact_discretisation))
    << ", \"loop_spectral_radius\": " << json_num(s.loop_spectral_radius)
    << ", \"loop_spectral_radius_design_model\": " << json_num(s.loop_design_model_spectral_radius)
    << ", \"loop_stable\": " << (s.loop_stable() ? "true" : "false") << "},\n";
  // The weights the designs used (design.weights) and the finger's scales they were carried over by.
  {
    const FingerScales f = r.config.finger_scales();
    const DesignWeights w = r.config.design_weights();
    o << "  \"design_weights\": {\"scaling\": " << json_str(to_string(r.config.weight_scaling))
      << ", \"inertia_kg_m2\": " << json_num(f.inertia) << ", \"length_m\": " << json_num(f.length)
      << ", \"time_s\": " << json_num(f.time) << ", \"inertia_ratio\": " << json_num(f.inertia_ratio)
      << ", \"length_ratio\": " << json_num(f.length_ratio) << ", \"time_ratio\": " << json_num(f.time_ratio)
      << ", \"free_r\": " << json_num(w.free_r) << ", \"free_qf_angle\": " << json_num(w.free_qf_angle)
      << ", \"free_qf_rate\": " << json_num(w.free_qf_rate) << ", \"contact_r1\": " << json_num(w.contact_r1)
      << ", \"contact_r2\": " << json_num(w.contact_r2) << ", \"contact_qf_angle\": " << json_num(w.contact_qf_angle)
      << ", \"contact_qf_rate\": " << json_num(w.contact_qf_rate) << "},\n";
  }
  o << "  \"simulation\": {\"status\": " << json_str(to_string(s.sim_status))
    << ", \"contact_time_s\": " << json_num(s.contact_time) << ", \"impact_impulse_Ns\": " << json_num(s.impact_impulse)
    << ", \"approach_velocity_m_s\": " << json_num(s.approach_velocity)
    << ", \"peak_lambda_N\": " << json_num(s.peak_lambda) << ", \"final_lambda_N\": " << json_num(s.final_lambda)
    << ", \"final_posture_error_deg\": " << json_num(s.final_posture_error_deg)
    << ", \"torque_jump_at_switch_Nm\": " << json_num(s.torque_jump_at_switch)
    << ", \"lambda_rise_time_s\": " << json_num(s.lambda_rise_time) << ", \"pulling_samples\": " << s.pulling_samples
    << ", \"first_pull_time_s\": " << json_num(s.first_pull_time) << "},\n";
  // Only with friction, so that the frictionless task's summary.json keeps its bytes.
  if (r.config.friction > 0) {
    const Vec2 ref = r.config.force_target();
    o << "  \"friction\": {\"mu\": " << json_num(r.config.friction)
      << ", \"force_angle_deg\": " << json_num(r.config.force_angle * 180 / M_PI) << ", \"force_ref_N\": ["
      << json_num(ref[0]) << ", " << json_num(ref[1]) << "], \"final_force_N\": [" << json_num(s.final_force[0])
      << ", " << json_num(s.final_force[1]) << "], \"direction_error_deg\": " << json_num(s.force_direction_error_deg)
      << ", \"magnitude_error_N\": " << json_num(s.force_magnitude_error)
      << ", \"max_cone_ratio\": " << json_num(s.max_cone_ratio) << ", \"slip_events\": " << s.slip_events
      << ", \"stick_events\": " << s.stick_events << ", \"liftoff_events\": " << s.liftoff_events << "},\n";
  }
  const TaskOutcome& v = s.outcome;
  const auto yes = [](bool b) { return b ? "true" : "false"; };
  o << "  \"outcome\": {\"succeeded\": " << yes(v.succeeded()) << ", \"touched_down\": " << yes(v.touched_down)
    << ", \"force_held\": " << yes(v.force_held) << ", \"posture_held\": " << yes(v.posture_held)
    << ", \"never_pulled\": " << yes(v.never_pulled) << ", \"lambda_target_N\": " << json_num(r.config.lambda_target())
    << ", \"lambda_tolerance_N\": " << json_num(r.config.success_lambda_tolerance)
    << ", \"posture_tolerance_deg\": " << json_num(r.config.success_posture_tolerance * 180 / M_PI)
    << ", \"failure\": " << json_str(v.failure()) << "}\n";
  o << "}\n";
  return o.str();
}

std::vector<std::string> write_task_outputs(const TaskResult& r, const std::string& dir) {
  // A NaN in the series may only follow a failed simulation (samples never reached stay NaN,
  // and those rows are dropped); a NaN anywhere else is a bug that must not reach a file.
  Eigen::Index rows = r.series.rows();
  for (Eigen::Index i = 0; i < r.series.rows(); ++i)
    if (!r.series.row(i).allFinite()) {
      if (r.summary.sim_status == SimStatus::Ok)
        throw std::runtime_error("internal error: non-finite value in row " + std::to_string(i) +
                                 " of the time series");
      rows = i;
      break;
    }
  TaskResult trimmed_view = r;
  trimmed_view.series.conservativeResize(rows, Eigen::NoChange);
  // The run's config, every key, as task.yaml: rerun it with --config.
  return write_folder_atomic(dir, {{"series.csv", series_csv(trimmed_view)},
                                   {"ilqr_trace.csv", trace_csv(r)},
                                   {"summary.json", summary_json(r)},
                                   {"task.yaml", write_task_yaml(r.config)},
                                   {"timings.json", timings_json(r)}});
}

}  // namespace finger_lq::io
