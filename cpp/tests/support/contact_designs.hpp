#pragma once
// The three reference problems of the contact design's tests (test_constrained_lq.cpp): the paper's
// finger on its surface (n = 3, m = 1), the same finger with its fingertip pinned (m = 2), and a 4-link
// chain against a tilted line (n = 4, m = 1, with references and x* off the manifold). Designed in
// finger_lq_test_support, compiled once: the n = 4 design is a size the library does not instantiate.
#include "finger_lq/control/constrained_lq.hpp"

namespace finger_lq::test {

//! The paper's finger on the surface x = 0 (eq. 52) with the weights of eq. 54 (lambda_ref < 0: none).
ConstrainedLqDesign<3, 1> paper_design(double lambda_ref = -1, int horizon = 100);
//! The paper's finger with the fingertip pinned where it touches (m = 2), with a state cost.
ConstrainedLqDesign<3, 2> pinned_design(int horizon = 100);
//! A 4-link chain against a tilted line through its fingertip, with a state cost, references and a
//! terminal target x* OFF the constraint manifold (where eqs. 23/34 and eq. 31 disagree). Its
//! references are drawn from test_utils.hpp's seeded generator: each call draws the next ones.
ConstrainedLqDesign<4, 1> chain4_design(int horizon = 80);

}  // namespace finger_lq::test
