#pragma once
// The index of a named column of a task's series (TaskResult::columns), for the tests that read the series.
#include <doctest/doctest.h>

#include <string>

#include "finger_lq/task_result.hpp"

namespace finger_lq::test {

//! The column called `name`; fails the test (and returns -1) if the series has none.
inline Eigen::Index column(const TaskResult& r, const std::string& name) {
  for (std::size_t i = 0; i < r.columns.size(); ++i)
    if (r.columns[i] == name) return static_cast<Eigen::Index>(i);
  FAIL("no column " << name);
  return -1;
}

}  // namespace finger_lq::test
