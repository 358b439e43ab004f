// A transport delay on the command (issue 18, item 4): the FIFO (sim/delayed_policy.hpp) applies step
// k - d's command at step k, allocation-free; the delayed loop's matrix (control/delayed_loop.hpp) is the
// recursion the FIFO produces and its spectral radius matches a scalar closed form; what a delay does to
// the paper's designed contact loop, measured.
#include <doctest/doctest.h>

#include <cmath>
#include <complex>
#include <cstdio>

#include "finger_lq/control/constrained_lq.hpp"
#include "finger_lq/control/delayed_loop.hpp"
#include "finger_lq/sim/delayed_policy.hpp"
#include "finger_lq/sim/hybrid_simulator.hpp"
#include "support/allocation_counter.hpp"
#include "support/contact_designs.hpp"
#include "support/paper_fixtures.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
MatX random_matrix(Eigen::Index rows, Eigen::Index cols, double lo, double hi) {
  MatX m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) m.col(j) = test::random_vector(rows, lo, hi);
  return m;
}

// A policy whose command names its step: tau = (k, 2k, 3k), controller id k mod 7.
struct StepStamp {
  template <class X>
  Command<3> operator()(const X&, double, int k) const {
    return Command<3>{Vec<3>(k, 2.0 * k, 3.0 * k), k % 7};
  }
};
}  // namespace

TEST_CASE("TheDelayedPolicyAppliesTheCommandOfStepKMinusD") {
  const Vec<6> x = Vec<6>::Zero();
  const Vec<3> initial(0.5, -0.5, 0.25);
  for (int d : {0, 1, 5, 20}) {
    auto delayed = make_delayed<3>(StepStamp{}, d, initial);
    CHECK(delayed.delay_steps() == d);
    for (int run = 0; run < 2; ++run) {  // reset() makes a second run the same as the first
      for (int k = 0; k < 60; ++k) {
        const Command<3> c = delayed(x, k * 1e-3, k);
        if (k < d) {
          CHECK(c.tau == initial);
          CHECK(c.controller == -1);
        } else {
          CHECK(c.tau == Vec<3>(k - d, 2.0 * (k - d), 3.0 * (k - d)));  // exact: small integers
          CHECK(c.controller == (k - d) % 7);
        }
      }
      delayed.reset(initial);
    }
  }
  // A plain-torque policy is tagged controller 0.
  auto plain = make_delayed<3>([](const Vec<6>&, double, int k) { return Vec<3>::Constant(k); }, 2, Vec<3>::Zero());
  for (int k = 0; k < 5; ++k) {
    const Command<3> c = plain(x, 0, k);
    CHECK(c.tau[0] == (k < 2 ? 0.0 : k - 2.0));
    CHECK(c.controller == (k < 2 ? -1 : 0));
  }
}

TEST_CASE("TheDelayedPolicyRejectsBadInputAndMakesNoAllocationInTheLoop") {
  auto field_of = [](auto&& make) {
    try {
      make();
    } catch (const InvalidArgument& e) {
      return e.field();
    }
    return std::string("(nothing thrown)");
  };
  CHECK(field_of([] { make_delayed<3>(StepStamp{}, -1, Vec<3>::Zero()); }) == "delay_steps");
  CHECK(field_of([] { make_delayed<3>(StepStamp{}, 3, Vec<3>::Constant(NAN)); }) == "initial");
  CHECK(field_of([] { delayed_loop_matrix(MatX::Identity(2, 2), MatX::Ones(2, 1), MatX::Ones(1, 2), -2); }) ==
        "delay_steps");
  CHECK(field_of([] { delayed_loop_matrix(MatX::Identity(2, 2), MatX::Ones(3, 1), MatX::Ones(1, 2), 1); }) == "B");
  CHECK(field_of([] { delayed_loop_matrix(MatX::Identity(2, 2), MatX::Ones(2, 1), MatX::Ones(2, 2), 1); }) == "Kx");

  // The simulator's step loop with a 20 ms delay on the PD press: no allocation after prepare().
  using Sim3 = HybridSimulator<3, 1>;
  const Sim3 sim(test::paper_chain(), test::paper_surface());
  Sim3::TrajectoryT tr;
  sim.prepare(tr);
  auto delayed = make_delayed<3>(test::PdPress{}, 20, Vec<3>::Zero());
  const long before = test::allocation_count();
  const SimStatus status = sim.run(test::at_rest(test::paper_start()), delayed, tr);
  const long made = test::allocation_count() - before;
  CHECK(status == SimStatus::Ok);
  CHECK(made == 0);
  // The first 20 steps hold the initial torque (id -1), then the PD law's, 20 steps late.
  CHECK(tr.samples[19].controller == -1);
  CHECK(tr.samples[19].tau == Vec<3>::Zero());
  CHECK(tr.samples[20].controller == 0);
}

TEST_CASE("TheDelayedLoopMatrixIsTheRecursionTheFifoProduces") {
  // A random loop (nr = 4, n = 2), its law u_k = -Kx x_k delayed by d through the FIFO, against
  // z_k = Z^k z_0 with z_0 = (x_0, 0, ..., 0) (the FIFO starts full of zero commands). The two evaluate
  // the same sums in a different order: with |x| = O(1) over 40 steps (A scaled so the loop stays
  // bounded) they agree to a few hundred ulps; 1e-12 of the scale bounds that and catches any wrong slot
  // (an off-by-one step changes x by O(0.1)).
  const Eigen::Index nr = 4, n = 2;
  const MatX A = 0.5 * random_matrix(nr, nr, -1, 1) + MatX::Identity(nr, nr) * 0.5;
  const MatX B = random_matrix(nr, n, -0.3, 0.3);
  const MatX Kx = random_matrix(n, nr, -0.5, 0.5);
  const VecX x0 = test::random_vector(nr, -1, 1);
  for (int d : {0, 1, 3, 8}) {
    auto law = [&](const VecX& x, double, int) { return Command<Dynamic>{VecX(-Kx * x), 0}; };
    DelayedPolicy<Dynamic, decltype(law)> delayed(law, d, VecX::Zero(n));
    const MatX Z = delayed_loop_matrix(A, B, Kx, d);
    REQUIRE(Z.rows() == nr + d * n);
    VecX z = VecX::Zero(Z.rows());
    z.head(nr) = x0;
    VecX x = x0;
    for (int k = 0; k < 40; ++k) {
      x = (A * x + B * delayed(x, 0, k).tau).eval();
      z = (Z * z).eval();
      const double scale = std::max(1.0, z.head(nr).cwiseAbs().maxCoeff());
      REQUIRE((x - z.head(nr)).cwiseAbs().maxCoeff() <= 1e-12 * scale);
    }
  }
}

TEST_CASE("TheDelayedSpectralRadiusMatchesTheScalarClosedForm") {
  // x+ = a x + b u_{k-1}, u = -c x: z^2 - a z + b c = 0, roots (a +- sqrt(a^2 - 4 b c)) / 2, real or complex.
  // A 2 x 2 eigenproblem with distinct roots is well conditioned: 1e-13 relative is round-off.
  for (double bc : {0.05, 0.2, 0.9, 1.5}) {
    const double a = 0.95;
    const std::complex<double> disc = std::sqrt(std::complex<double>(a * a - 4 * bc));
    const double rho = std::max(std::abs((a + disc) / 2.0), std::abs((a - disc) / 2.0));
    const MatX A = MatX::Constant(1, 1, a), B = MatX::Constant(1, 1, 0.5), K = MatX::Constant(1, 1, bc / 0.5);
    CHECK(delayed_loop_spectral_radius(A, B, K, 1) == doctest::Approx(rho).epsilon(1e-13));
    CHECK(delayed_loop_spectral_radius(A, B, K, 0) == doctest::Approx(std::abs(a - bc)).epsilon(1e-13));
  }
  // The margin: stable for d = 0 (|a - bc| < 1) and d = 1 while b c < 1 (the product of the roots), not beyond.
  const MatX A = MatX::Constant(1, 1, 0.95), B = MatX::Constant(1, 1, 1.0);
  CHECK(delay_margin_steps(A, B, MatX::Constant(1, 1, 0.9), 1) == 1);
  CHECK(delay_margin_steps(A, B, MatX::Constant(1, 1, 1.5), 1) == 0);
  CHECK(delay_margin_steps(A, B, MatX::Constant(1, 1, 2.5), 1) == -1);
}

TEST_CASE("WhatADelayDoesToThePapersContactLoop") {
  // The paper's contact design (eq. 54 with lambda_ref = 0.1) and its gain at the design's first step
  // (LoopCheck's), on the exact ZOH model of the finger between control instants. Without delay this is
  // LoopCheck's spectral radius (the same matrix, the same eigensolver: equal to round-off).
  const auto design = test::paper_design(0.1, 250);
  const MatX& Kx0 = design.riccati.Kx[0];
  const MatX& A = design.continuous.exact.A;
  const MatX& B = design.continuous.exact.B;
  CHECK(delayed_loop_spectral_radius(A, B, Kx0, 0) == doctest::Approx(design.loop.spectral_radius).epsilon(1e-12));
  const int margin = delay_margin_steps(A, B, Kx0, 100);
  CHECK(margin >= 0);  // the design is stable without delay (LoopCheck says so)
  std::printf("paper contact loop (dt = 1 ms), rho against the command delay d:");
  for (int d : {0, 1, 2, 5, 10, 20, 30, 40, 60, 80, 100})
    std::printf(" d=%d: %.6f;", d, delayed_loop_spectral_radius(A, B, Kx0, d));
  std::printf(" delay margin %d steps (scan to 100)\n", margin);
}
