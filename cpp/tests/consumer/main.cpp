// Uses the installed headers: the paper's finger on the surface, its tip on x = 0.
#include <finger_lq/finger_lq.hpp>

#include <cmath>
#include <cstdio>

int main() {
  const finger_lq::Chain<3> chain(finger_lq::ChainParams::paper());
  const double deg = M_PI / 180.0;
  // phi_3 = theta1 + theta2 + theta3 with cos(phi_3) = -0.6 (problem.md).
  const finger_lq::Vec<3> theta(60 * deg, 30 * deg, std::acos(-0.6) - 90 * deg);
  const double px = chain.fingertip(theta).x();
  std::printf("finger_lq %s: fingertip x = %.3e m\n", finger_lq::version, px);
  return std::abs(px) < 1e-12 ? 0 : 1;  // on the surface to round-off (problem.md)
}
