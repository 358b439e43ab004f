#pragma once
// The paper's finger, surface and postures (docs/reference_problem.md §1-§4), and two torque laws
// the simulator tests drive it with. Compiled once in finger_lq_test_support.
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/constraint.hpp"

namespace finger_lq::test {

constexpr double kDeg = 3.14159265358979323846 / 180;

//! The start of the free phase, (78.41, 28.04, 28.09) deg [rad] (§4).
Vec<3> paper_start();
//! The contact equilibrium, (60, 30, 36.8699) deg [rad], exactly on x = 0 (§3).
Vec<3> paper_theta0();
//! (q, 0): the posture at rest (6).
Vec<6> at_rest(const Vec<3>& q);
//! The paper's 3-link finger (§1).
const Chain<3>& paper_chain();
//! The surface x = 0 (eq. 52).
const Constraint<1>& paper_surface();

//! PD to theta0 plus the force-production torque J_Phi^T lambda_ref (the shape of u0 in the paper).
struct PdPress {
  double kp = 0.05, kd = 0.004, lambda_ref = 0.1;
  Vec<3> operator()(const Vec<6>& x, double t, int k) const;
};

//! Presses, pulls (c < 0 for 0.1 < t < 0.3 s), presses again: c(t) = 0.05 cos(2 pi t / 0.4) N
//! along J_Phi^T, with a PD to theta0 and joint damping.
Vec<3> press_pull_press(const Vec<6>& x, double t, int k);

}  // namespace finger_lq::test
