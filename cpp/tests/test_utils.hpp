#pragma once
// Shared test helpers: named tolerances (each with its reason), seeded random states,
// matrix comparison that is relative to the scale of the expected value.
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "finger_lq/fwd.hpp"

namespace finger_lq::test {

// Round-off of a closed form evaluated two ways: a few dozen flops of O(1) terms, so a
// relative error of a few hundred ulps (1e-13) is the most that honest arithmetic loses.
constexpr double kRoundOff = 1e-12;
// Central differences with h = cbrt(eps) ~ 6e-6: truncation O(h^2) ~ 4e-11 times the third
// derivative, round-off O(eps/h) ~ 4e-11; 1e-7 relative leaves margin for the O(10) derivative
// scales of the chain while still catching any wrong term (those are O(1) relative).
constexpr double kCentralDiff = 1e-7;

//! Seeded generator: the tests are deterministic.
inline std::mt19937& rng() {
  static std::mt19937 g(20261213u);
  return g;
}
inline double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }
inline VecX random_vector(Eigen::Index n, double lo, double hi) {
  VecX v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = uniform(lo, hi);
  return v;
}

//! max |a - b| <= tol * max(1e-300, max |b|): relative to the scale of the expected matrix.
template <class A, class B>
bool close_rel(const A& a, const B& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() <= tol * scale;
}
template <class A, class B>
double rel_err(const A& a, const B& b) {
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

}  // namespace finger_lq::test
