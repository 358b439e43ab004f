#pragma once
// The task's two tables, series.csv's and ilqr_trace.csv's: each column once, its name beside the
// value it holds, so that the names and the values cannot drift apart.
#include <cstdio>
#include <string>
#include <vector>

#include "finger_lq/control/ilqr_result.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/sim/sample.hpp"

namespace finger_lq::detail {

//! One column (or, per_joint, one column per joint) of the time series. SI units in the name.
template <int N>
struct SeriesColumn {
  const char* name;  //!< printf pattern; per-joint columns take the 1-based joint number for %d
  bool per_joint;
  Scalar (*value)(const Sample<N, 1>& s, int joint);
};

template <int N>
struct SeriesTable {
  using S = Sample<N, 1>;
  static constexpr SeriesColumn<N> columns[] = {
      {"t_s", false, [](const S& s, int) { return s.t; }},
      {"step", false, [](const S& s, int) { return Scalar(s.step); }},
      {"phase", false, [](const S& s, int) { return Scalar(static_cast<int>(s.phase)); }},  // 0 free, 1 contact
      {"controller", false, [](const S& s, int) { return Scalar(s.controller); }},          // ControllerId
      {"theta%d_rad", true, [](const S& s, int i) { return s.theta[i]; }},
      {"thetadot%d_rad_s", true, [](const S& s, int i) { return s.thetadot[i]; }},
      {"tau%d_Nm", true, [](const S& s, int i) { return s.tau[i]; }},
      {"lambda_N", false, [](const S& s, int) { return s.lambda[0]; }},
      {"tip_x_m", false, [](const S& s, int) { return s.tip.x(); }},
      {"tip_y_m", false, [](const S& s, int) { return s.tip.y(); }},
      {"phi_m", false, [](const S& s, int) { return s.phi[0]; }},
      {"phidot_m_s", false, [](const S& s, int) { return s.phidot[0]; }},
      {"force_x_N", false, [](const S& s, int) { return s.force.x(); }},
      {"force_y_N", false, [](const S& s, int) { return s.force.y(); }},
      {"pulling", false, [](const S& s, int) { return Scalar(s.pulling ? 1 : 0); }},
  };
};

//! The series' column names for n joints, in the table's order.
template <int N>
std::vector<std::string> series_columns(int n) {
  std::vector<std::string> names;
  for (const auto& c : SeriesTable<N>::columns) {
    for (int i = 0; i < (c.per_joint ? n : 1); ++i) {
      char buf[32];
      std::snprintf(buf, sizeof buf, c.name, i + 1);
      names.push_back(buf);
    }
  }
  return names;
}

//! One row of the series from a sample, in the table's order (the row has series_columns(n).size() entries).
template <int N, class Row>
void fill_series_row(const Sample<N, 1>& s, int n, Row&& row) {
  Eigen::Index c = 0;
  for (const auto& col : SeriesTable<N>::columns) {
    for (int i = 0; i < (col.per_joint ? n : 1); ++i) row(c++) = col.value(s, i);
  }
}

//! One column of the iLQR trace.
struct TraceColumn {
  const char* name;
  Scalar (*value)(const IlqrIteration& it);
};

inline constexpr TraceColumn kTraceTable[] = {
    {"iteration", [](const IlqrIteration& it) { return Scalar(it.iteration); }},
    {"cost", [](const IlqrIteration& it) { return it.cost; }},
    {"cost_change", [](const IlqrIteration& it) { return it.cost_change; }},
    {"expected_change", [](const IlqrIteration& it) { return it.expected_change; }},
    {"step", [](const IlqrIteration& it) { return it.step; }},
    {"regularisation", [](const IlqrIteration& it) { return it.regularization; }},
    {"gradient_norm", [](const IlqrIteration& it) { return it.gradient_norm; }},
    {"relative_gradient", [](const IlqrIteration& it) { return it.relative_gradient; }},
    {"derivatives_s", [](const IlqrIteration& it) { return it.derivatives_s; }},
    {"backward_s", [](const IlqrIteration& it) { return it.backward_s; }},
    {"forward_s", [](const IlqrIteration& it) { return it.forward_s; }},
};

inline std::vector<std::string> trace_columns() {
  std::vector<std::string> names;
  for (const auto& c : kTraceTable) names.push_back(c.name);
  return names;
}

}  // namespace finger_lq::detail
