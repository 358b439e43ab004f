// Bad input gets InvalidArgument (or NumericalError for a singular posture) naming the field.
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "finger_lq/model/dynamics.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
template <class Fn>
std::string message_of(Fn&& fn) {
  try {
    fn();
  } catch (const InvalidArgument& e) {
    return std::string("InvalidArgument: ") + e.what();
  } catch (const NumericalError& e) {
    return std::string("NumericalError: ") + e.what();
  }
  return "no exception";
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_CASE("NonPositiveLengthOrMassIsRejectedByName") {
  ChainParams p = ChainParams::paper();
  p.lengths[1] = 0;
  CHECK(contains(message_of([&] { Chain<3> c(p); }), "InvalidArgument: ChainParams: lengths[1] must be > 0"));
  p = ChainParams::paper();
  p.masses[2] = -0.1;
  CHECK(contains(message_of([&] { Chain<3> c(p); }), "masses[2] must be > 0"));
  p = ChainParams::paper();
  p.masses[0] = NAN;
  CHECK(contains(message_of([&] { Chain<3> c(p); }), "masses must be finite"));
  p = ChainParams::paper();
  p.gravity = Vec2(INFINITY, 0);
  CHECK(contains(message_of([&] { Chain<3> c(p); }), "gravity must be finite"));
  p = ChainParams::paper();
  p.com_offsets[0] = 1.0;
  CHECK(contains(message_of([&] { Chain<3> c(p); }), "com_offsets[0] must lie in [0, lengths[0]]"));
}

TEST_CASE("WrongSizesAreRejectedByName") {
  ChainParams p = ChainParams::paper();
  CHECK(contains(message_of([&] { Chain<4> c(p); }), "Chain: params.lengths must have size 4, got 3"));
  p.masses = VecX::Ones(2);
  CHECK(contains(message_of([&] { Chain<Dynamic> c(p); }), "masses must have size 3, got 2"));
  const Chain<Dynamic> chain(ChainParams::paper());
  CHECK(contains(message_of([&] { chain.fingertip(VecX::Zero(4)); }), "Chain: theta must have size 3, got 4"));
  CHECK(contains(message_of([&] { free_dynamics(chain, VecX::Zero(5), VecX::Zero(3)); }),
                 "free_dynamics: x must have size 6, got 5"));
  CHECK(contains(message_of([&] { free_dynamics(chain, VecX::Zero(6), VecX::Zero(2)); }),
                 "free_dynamics: u must have size 3, got 2"));
}

TEST_CASE("ZeroConstraintNormalIsRejected") {
  CHECK(
      contains(message_of([] { Constraint<1>::line(Vec2::Zero(), 0); }), "Constraint::line: normal must be non-zero"));
  Mat<2, 2> N;
  N << 1, 0, 2, 0;
  CHECK(contains(message_of([&] { Constraint<2> c(N, Vec2::Zero()); }), "linearly independent"));
  CHECK(contains(message_of([] { Constraint<1>::line(Vec2(NAN, 1), 0); }), "normal must be finite"));
}

TEST_CASE("TwoRowNormalsAreRefusedExactlyWhereTheirSvdSaysRankOne") {
  // The constructor decides rank 1 by the 2 x 2 singular values in closed form; Eigen's JacobiSVD is
  // the reference. Rows at angles 10^-e apart, e = 8 ... 16, straddle the 1e-12 threshold (smin / smax
  // ~ angle / 2 for unit rows); either method is accurate to ~eps relative there, so no case lies
  // within round-off of the threshold except by chance, and none does for these angles.
  for (int e = 8; e <= 16; ++e) {
    for (double scale : {1e-150, 1.0, 1e150}) {  // scaled so that f and det over/underflow unscaled
      const double angle = std::pow(10.0, -e);
      Mat<2, 2> N;
      N << scale, 0, scale * std::cos(angle), scale * std::sin(angle);
      const Eigen::JacobiSVD<Mat<2, 2>> svd(N);
      const bool independent = svd.singularValues()(1) > 1e-12 * svd.singularValues()(0);
      const std::string msg = message_of([&] { Constraint<2> c(N, Vec2::Zero()); });
      INFO("angle 1e-" << e << ", scale " << scale << ": " << msg);
      CHECK(contains(msg, "linearly independent") == !independent);
    }
  }
}

TEST_CASE("RankDeficientConstraintJacobianIsANumericalErrorNamingTheRank") {
  // Fully stretched 3-link finger: the fingertip can only move perpendicular to the chain, so
  // a pinned fingertip (m = 2) has rank(dPhi/dp J) = 1.
  const Chain<3> chain(ChainParams::paper());
  const auto pin = Constraint<2>::pinned(Vec2(0.17, 0));
  const Vec<6> x = Vec<6>::Zero();
  const std::string msg = message_of([&] { contact_dynamics(chain, pin, x, Vec<3>::Zero().eval()); });
  CHECK(contains(msg, "NumericalError: contact_dynamics"));
  CHECK(contains(msg, "rank m = 2, got rank 1"));
}

TEST_CASE("ExceptionsCarryTheFieldAndTheRank") {
  // What the Python bindings hand on as finger_lq.InvalidArgument.field and NumericalError.rank.
  ChainParams p = ChainParams::paper();
  p.masses[2] = -0.1;
  try {
    p.validate();
    FAIL("no exception");
  } catch (const InvalidArgument& e) {
    CHECK(e.field() == "masses");
  }
  const Chain<Dynamic> chain(ChainParams::paper());
  try {
    free_dynamics(chain, VecX::Zero(5), VecX::Zero(3));
    FAIL("no exception");
  } catch (const InvalidArgument& e) {
    CHECK(e.field() == "x");
  }
  try {
    Constraint<1>::line(Vec2::Zero(), 0);
    FAIL("no exception");
  } catch (const InvalidArgument& e) {
    CHECK(e.field().empty());  // a message without a field
  }
  const Chain<3> c3(ChainParams::paper());
  try {
    contact_dynamics(c3, Constraint<2>::pinned(Vec2(0.17, 0)), Vec<6>::Zero().eval(), Vec<3>::Zero().eval());
    FAIL("no exception");
  } catch (const NumericalError& e) {
    CHECK(e.quantity() == "J_Phi");
    CHECK(e.rank() == 1);
    CHECK(e.expected_rank() == 2);
  }
}
