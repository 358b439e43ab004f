#include "support/contact_designs.hpp"

#include <cmath>

#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"
#include "test_utils.hpp"

namespace finger_lq::test {
namespace {
const double kDeg = M_PI / 180.0;
//! The paper's equilibrium exactly on the surface, written as test_constrained_lq.cpp writes it.
Vec<3> paper_theta0() { return Vec<3>(60 * kDeg, 30 * kDeg, std::acos(-0.6) - M_PI / 2); }
}  // namespace

ConstrainedLqDesign<3, 1> paper_design(double lambda_ref, int horizon) {
  auto s = ConstrainedLqSettings::paper(3, 1, 1e-3, horizon);
  if (lambda_ref >= 0) s.lambda_ref = VecX::Constant(1, lambda_ref);
  return design_constrained_lq(Chain<3>(ChainParams::paper()), Constraint<1>::paper_surface(), paper_theta0(),
                               Vec<1>(0.1), s);
}

ConstrainedLqDesign<3, 2> pinned_design(int horizon) {
  const Chain<3> chain(ChainParams::paper());
  auto s = ConstrainedLqSettings::paper(3, 2, 1e-3, horizon);
  s.Q = MatX::Identity(6, 6);
  s.Q(0, 0) = 2;
  s.Q.bottomRightCorner(3, 3) *= 0.1;
  s.P = 1e-3 * MatX::Identity(2, 2);
  s.R = 1e-5 * MatX::Identity(3, 3);
  return design_constrained_lq(chain, Constraint<2>::pinned(chain.fingertip(paper_theta0())), paper_theta0(),
                               Vec<2>(0.1, -0.03), s);
}

ConstrainedLqDesign<4, 1> chain4_design(int horizon) {
  const Chain<4> chain(ChainParams::uniform(4));
  const Vec<4> theta0(50 * kDeg, 30 * kDeg, 20 * kDeg, 25 * kDeg);
  const Vec2 normal(1, 0.3);
  const auto line = Constraint<1>::line(normal, normal.dot(chain.fingertip(theta0)));
  ConstrainedLqSettings s;
  s.linearisation.dt = 2e-3;
  s.horizon = horizon;
  s.Q = MatX::Identity(8, 8);
  s.Q.bottomRightCorner(4, 4) *= 0.1;
  s.Qf = 10 * MatX::Identity(8, 8);
  s.P = 2e-3 * MatX::Identity(1, 1);
  s.R = 1e-5 * MatX::Identity(4, 4);
  VecX x0(8);
  x0 << theta0, Vec<4>::Zero();
  s.x_star = x0 + 0.02 * random_vector(8, -1, 1);
  s.x_ref = x0 + 0.01 * random_vector(8, -1, 1);
  s.lambda_ref = VecX::Constant(1, 0.25);
  s.u_ref = 0.01 * random_vector(4, -1, 1);
  return design_constrained_lq(chain, line, theta0, Vec<1>(0.2), s);
}

}  // namespace finger_lq::test
