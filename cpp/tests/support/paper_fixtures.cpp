#include "paper_fixtures.hpp"

#include <cmath>

#include "finger_lq/model/dynamics.hpp"

namespace finger_lq::test {

Vec<3> paper_start() { return Vec<3>(78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg); }
Vec<3> paper_theta0() { return Vec<3>(60 * kDeg, 30 * kDeg, std::acos(-0.6) - 90 * kDeg); }
Vec<6> at_rest(const Vec<3>& q) {
  Vec<6> x;
  x << q, Vec<3>::Zero();
  return x;
}
const Chain<3>& paper_chain() {
  static const Chain<3> c(ChainParams::paper());
  return c;
}
const Constraint<1>& paper_surface() {
  static const Constraint<1> c = Constraint<1>::paper_surface();
  return c;
}

Vec<3> PdPress::operator()(const Vec<6>& x, double, int) const {
  const Vec<3> q = x.head<3>();
  const Vec<3> ff = paper_chain().jacobian(paper_theta0()).transpose() * Vec2(lambda_ref, 0);
  return kp * (paper_theta0() - q) - kd * x.tail<3>() + ff;
}

Vec<3> press_pull_press(const Vec<6>& x, double t, int) {
  const double c = 0.05 * std::cos(2 * M_PI * t / 0.4);
  const Mat<1, 3> J = constraint_jacobian(paper_chain(), paper_surface(), x.head<3>().eval());
  return J.transpose() * c - 0.004 * x.tail<3>() + 0.05 * (paper_theta0() - x.head<3>());
}

}  // namespace finger_lq::test
