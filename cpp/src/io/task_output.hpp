#pragma once
//! A task result as files: the time series CSV, the iLQR trace CSV and a JSON summary.
//! Numbers are written with 17 significant digits (they parse back to the same double), so the
//! CLI and Python give the same bytes for the same config.
#include <string>
#include <vector>

#include "finger_lq/task.hpp"

namespace finger_lq::io {

std::string series_csv(const TaskResult& result);    //!< header + one row per instant
std::string trace_csv(const TaskResult& result);     //!< header + one row per iLQR iteration
std::string summary_json(const TaskResult& result);  //!< the summary, NaN written as null
//! The run's wall-clock times (stages, and the trace's per-iteration *_s columns): kept out of the
//! other files, which are then the same bytes for the same config.
std::string timings_json(const TaskResult& result);

//! Checks that the result holds no NaN where a value must exist (every sample up to a failure)
//! and writes series.csv, ilqr_trace.csv, summary.json, task.yaml and timings.json into `dir` as one set
//! (output_folder.hpp: whole or not at all, one run at a time). Returns the paths written. Throws
//! std::runtime_error (the folder's old set, or nothing, left in place) if the set cannot be written.
std::vector<std::string> write_task_outputs(const TaskResult& result, const std::string& dir);

}  // namespace finger_lq::io
