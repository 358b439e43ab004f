#pragma once
// Counts every heap allocation of the process: linking this replaces the global operator new
// (all forms), so a test can count the allocations made inside a window, std::vector growth and
// std::string building included (Eigen's own check, EIGEN_RUNTIME_NO_MALLOC, sees only Eigen's).

namespace finger_lq::test {

//! Allocations through operator new since the start of the process.
long allocation_count();

}  // namespace finger_lq::test
