#pragma once
//! A task result as files: the time series CSV, the iLQR trace CSV and a JSON summary.
//! Numbers are written with 17 significant digits (they parse back to the same double), so the
//! CLI and Python give the same bytes for the same config.
#include <string>
#include <vector>

#include "finger_lq/task.hpp"

namespace finger_lq::io {

std::string series_csv(const TaskResult& result);   //!< header + one row per instant
std::string trace_csv(const TaskResult& result);    //!< header + one row per iLQR iteration
std::string summary_json(const TaskResult& result); //!< the summary, NaN written as null

//! Checks that the result holds no NaN where a value must exist (every sample up to a failure)
//! and writes series.csv, ilqr_trace.csv and summary.json into `dir`, each atomically. Returns
//! the paths written. Throws std::runtime_error (nothing written) if a file cannot be written.
std::vector<std::string> write_task_outputs(const TaskResult& result, const std::string& dir);

}  // namespace finger_lq::io
