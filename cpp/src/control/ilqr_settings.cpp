// iLQR settings validation, compiled once.
#include "finger_lq/control/ilqr_settings.hpp"

#include <cmath>
#include <string>

#include "finger_lq/errors.hpp"

namespace finger_lq {

void IlqrSettings::validate() const {
  const char* w = "IlqrSettings";
  auto req = [w](bool ok, const char* field, const char* expected, Scalar got) {
    if (!ok)
      throw InvalidArgument(std::string(w) + ": " + field + " must be " + expected + ", got " + detail::fmt(got),
                            field);
  };
  // At most kMaxIterations: the cost history and the trace are reserved up front (so that a re-solve
  // allocates nothing), and 1e8 asked for gigabytes before the first iteration.
  req(max_iterations >= 0 && max_iterations <= kMaxIterations, "max_iterations", "in [0, 100000]", max_iterations);
  req(gradient_tolerance >= 0 && std::isfinite(gradient_tolerance), "gradient_tolerance", ">= 0", gradient_tolerance);
  req(cost_tolerance >= 0 && std::isfinite(cost_tolerance), "cost_tolerance", ">= 0", cost_tolerance);
  req(max_line_search >= 1, "max_line_search", ">= 1", max_line_search);
  req(line_search_factor > 0 && line_search_factor < 1, "line_search_factor", "in (0, 1)", line_search_factor);
  req(armijo >= 0 && armijo < 1, "armijo", "in [0, 1)", armijo);
  req(reg_min > 0 && std::isfinite(reg_min), "reg_min", "> 0", reg_min);
  req(reg_max > reg_min && std::isfinite(reg_max), "reg_max", "> reg_min", reg_max);
  req(reg_init >= 0 && reg_init <= reg_max, "reg_init", "in [0, reg_max]", reg_init);
  req(reg_factor > 1 && std::isfinite(reg_factor), "reg_factor", "> 1", reg_factor);
  req(end_game_contraction >= 0 && end_game_contraction <= 1, "end_game_contraction", "in [0, 1]",
      end_game_contraction);
  req(end_game_stall >= 0 && end_game_stall <= 1, "end_game_stall", "in [0, 1]", end_game_stall);
}

}  // namespace finger_lq
