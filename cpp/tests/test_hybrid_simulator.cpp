// The hybrid simulator (sim/hybrid_simulator.hpp): event location against closed forms and an
// independent fine-step reference, energy conservation of the free phase, the impact law
// against a dense KKT solve, the constraint held during contact, unilateral liftoff,
// determinism (the step loop's allocation-free promise is tested in test_no_malloc.cpp).
#include "finger_lq/sim/hybrid_simulator.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstring>

#include "support/paper_fixtures.hpp"
#include "test_utils.hpp"

using namespace finger_lq;
using finger_lq::test::rel_err;

namespace {

using Sim3 = HybridSimulator<3, 1>;
using test::at_rest;
using test::kDeg;
using test::paper_chain;
using test::paper_start;
using test::paper_surface;
using test::paper_theta0;
using test::PdPress;
using test::press_pull_press;

//! A constant torque that pushes the fingertip of the start posture towards +x (the surface x = 0).
struct ConstantPush {
  Vec<3> tau;
  explicit ConstantPush(double force = 0.02)
      : tau(paper_chain().jacobian(paper_start()).transpose() * Vec2(force, 0)) {}
  Vec<3> operator()(const Vec<6>&, double, int) const { return tau; }
};

Vec<3> zero_torque(const Vec<6>&, double, int) { return Vec<3>::Zero(); }

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }
template <class A>
bool same_bits(const A& a, const A& b) {
  if (a.size() != b.size()) return false;
  return std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}
template <int N, int M>
bool same_sample(const Sample<N, M>& a, const Sample<N, M>& b) {
  return same_bits(a.t, b.t) && a.step == b.step && a.phase == b.phase && a.controller == b.controller &&
         a.pulling == b.pulling && same_bits(a.theta, b.theta) && same_bits(a.thetadot, b.thetadot) &&
         same_bits(a.tau, b.tau) && same_bits(a.lambda, b.lambda) && same_bits(a.tip, b.tip) &&
         same_bits(a.tip_velocity, b.tip_velocity) && same_bits(a.phi, b.phi) && same_bits(a.phidot, b.phidot) &&
         same_bits(a.force, b.force);
}

//! An independent integrator for the references: classical RK4 of eq. 6 written out here.
Vec<6> reference_rk4(const Vec<6>& x, const Vec<3>& u, double h) {
  const Chain<3>& c = paper_chain();
  auto f = [&](const Vec<6>& y) { return free_dynamics(c, y, u); };
  const Vec<6> k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
  return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

double kinetic(const Sample<3, 1>& s) { return paper_chain().kinetic_energy(s.theta, s.thetadot); }

}  // namespace

// ======================================================================== settings

TEST_CASE("SettingsValidateNamesTheBadField") {
  auto bad = [](auto edit, const char* field) {
    SimSettings s;
    edit(s);
    try {
      s.validate();
      FAIL("validate() accepted a bad ", field);
    } catch (const InvalidArgument& e) {
      CHECK_MESSAGE(std::string(e.what()).find(field) != std::string::npos, e.what());
    }
  };
  bad([](SimSettings& s) { s.dt = 0; }, "dt");
  bad([](SimSettings& s) { s.dt = NAN; }, "dt");
  bad([](SimSettings& s) { s.substeps = 0; }, "substeps");
  bad([](SimSettings& s) { s.t_final = -1; }, "t_final");
  bad([](SimSettings& s) { s.t_final = 0.6005; }, "whole number of control periods");
  bad([](SimSettings& s) { s.event_tolerance = 0; }, "event_tolerance");
  bad([](SimSettings& s) { s.restitution = 1.5; }, "restitution");
  bad([](SimSettings& s) { s.restitution = -0.1; }, "restitution");
  bad([](SimSettings& s) { s.min_bounce_velocity = -1; }, "min_bounce_velocity");
  bad([](SimSettings& s) { s.baumgarte_alpha = -1; }, "baumgarte_alpha");
  bad([](SimSettings& s) { s.baumgarte_alpha = 2e4; }, "baumgarte_alpha");
  bad([](SimSettings& s) { s.projection_tolerance = 0; }, "projection_tolerance");
  bad([](SimSettings& s) { s.max_events = -1; }, "max_events");
  bad([](SimSettings& s) { s.start_contact_tolerance = 0; }, "start_contact_tolerance");
  CHECK_NOTHROW(SimSettings().validate());
  CHECK(SimSettings().steps() == 600);
}

TEST_CASE("AStartOnOrThroughTheSurfaceIsRejected") {
  const Sim3 sim(paper_chain(), paper_surface());
  // theta0 puts the fingertip on x = 0 (to round-off): not strictly on the free side.
  Vec<6> x = at_rest(paper_theta0());
  x[0] -= 0.1;  // MCP flexed less: the fingertip moves through the surface (x > 0)
  CHECK(paper_chain().fingertip(x.head<3>()).x() > 0);
  CHECK_THROWS_WITH_AS(sim.initial_state(x), doctest::Contains("through the surface"), InvalidArgument);
  CHECK_THROWS_AS(sim.initial_state(Vec<6>::Constant(NAN)), InvalidArgument);
  CHECK_NOTHROW(sim.initial_state(at_rest(paper_start())));
}

TEST_CASE("SwitchStepIsTheFirstGridPointAtOrAfterTheSwitchTime") {
  CHECK(switch_step(0.35, 1e-3) == 350);
  CHECK(switch_step(0.3505, 1e-3) == 351);
  CHECK(switch_step(0.0, 1e-3) == 0);
  CHECK_THROWS_AS(switch_step(-1, 1e-3), InvalidArgument);
}

// ======================================================================== events

TEST_CASE("ContactTimeOfAConstantVelocityLinkMatchesTheClosedForm") {
  // One link of length l rotating freely at constant rate w (no torque, no gravity: thetaddot = 0
  // exactly, so RK4 is exact) reaches the line x = c at cos(theta0 + w t) = c / l.
  const double l = 0.1, c = -0.05, w = -2.0, th0 = 0.9 * M_PI;
  const Chain<1> link(ChainParams::point_masses(VecX::Constant(1, l), VecX::Constant(1, 0.1)));
  const auto line = Constraint<1>::line(Vec2(1, 0), c);                       // Phi = x - c
  const double t_exact = (std::acos(c / l) + 2 * M_PI - th0 - 2 * M_PI) / w;  // acos in [0, pi]: 2pi/3
  REQUIRE(t_exact > 0);
  for (double tol : {1e-6, 1e-9, 1e-12}) {
    SimSettings s;
    s.t_final = 0.5;
    s.event_tolerance = tol;
    const HybridSimulator<1, 1> sim(link, line, s);
    const auto tr = sim.simulate(Vec2(th0, w), [](const Vec2&, double, int) { return Vec<1>::Zero().eval(); });
    REQUIRE(tr.status == SimStatus::Ok);
    REQUIRE(tr.count(EventKind::Touchdown) == 1);
    const auto& e = *tr.first(EventKind::Touchdown);
    // The located time is the upper end of a bracket no wider than tol around the exact root;
    // 1e-15 s covers the round-off of t = k dt + s h and of acos (a few ulps of 0.37 s).
    CHECK(e.bracket <= tol);
    CHECK(e.t >= t_exact - 1e-15);
    CHECK(e.t - t_exact <= tol + 1e-15);
    // Not snapped to the substep grid: the closed-form time is 1.2e-5 s from its nearest grid point.
    const double h = s.substep();
    CHECK(std::abs(e.t - h * std::round(e.t / h)) > 1e-6);
    // A plastic impact of a single link stops it: J_Phi is a non-zero scalar.
    CHECK(std::abs(e.after.thetadot[0]) <= 1e-15 * std::abs(w));
    CHECK(e.impulse[0] > 0);
  }
}

TEST_CASE("ContactTimeAndFreeMotionMatchAnIndependentFineStepReference") {
  // The paper's finger from (78.41, 28.04, 28.09) deg at rest under a constant push, and under
  // a PD law (a zero-order hold that changes the torque every 1 ms). Reference: this file's
  // own RK4 with h = 1e-6 s (100 times finer), the root between the two reference points that
  // bracket Phi = 0 found on the cubic Hermite interpolant of (Phi, Phidot).
  auto check_against_reference = [](auto policy, const char* name) {
    INFO(std::string(name));
    const Chain<3>& c = paper_chain();
    const auto surface = paper_surface();
    SimSettings s;
    const Sim3 sim(c, surface, s);
    const auto tr = sim.simulate(at_rest(paper_start()), policy);
    REQUIRE(tr.status == SimStatus::Ok);
    REQUIRE(tr.first(EventKind::Touchdown) != nullptr);
    const double t_sim = tr.contact_time();

    const int fine = 100;
    const double h = s.dt / fine;
    Vec<6> x = at_rest(paper_start());
    double t_ref = NAN, max_state_err = 0;
    for (int k = 0; k < s.steps() && std::isnan(t_ref); ++k) {
      max_state_err = std::max(max_state_err, rel_err(tr.samples[k].thetadot, x.tail<3>().eval()));
      const Vec<3> u = policy(x, k * s.dt, k);
      for (int j = 0; j < fine; ++j) {
        const Vec<6> x1 = reference_rk4(x, u, h);
        const double p0 = surface.value(c.fingertip(x.head<3>()))[0], p1 = surface.value(c.fingertip(x1.head<3>()))[0];
        if (p0 < 0 && p1 >= 0) {
          const double d0 = (surface.jacobian() * c.jacobian(x.head<3>()) * x.tail<3>())(0) * h;
          const double d1 = (surface.jacobian() * c.jacobian(x1.head<3>()) * x1.tail<3>())(0) * h;
          auto hermite = [&](double r) {
            const double r2 = r * r, r3 = r2 * r;
            return (2 * r3 - 3 * r2 + 1) * p0 + (r3 - 2 * r2 + r) * d0 + (-2 * r3 + 3 * r2) * p1 + (r3 - r2) * d1;
          };
          double lo = 0, hi = 1;
          for (int it = 0; it < 80; ++it) (hermite(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
          t_ref = k * s.dt + (j + lo) * h;
          break;
        }
        x = x1;
      }
    }
    REQUIRE(!std::isnan(t_ref));
    MESSAGE(std::string(name), ": t_sim = ", t_sim, ", t_ref = ", t_ref, ", diff = ", t_sim - t_ref, ", state err ",
            max_state_err);
    // Before contact the two integrations agree to RK4's global error at h = 1e-4 s (~1e-12
    // relative for these smooth motions, measured: the error shrinks 16x when h halves);
    // 1e-9 relative would still catch a wrong hold (a one-substep shift is ~1e-3 relative).
    CHECK(max_state_err < 1e-9);
    // The event time: the 1e-9 s bracket plus the Hermite interpolation error (O(h^4) of a
    // 1e-6 s step, < 1e-18 s) plus the state error divided by the approach speed (~1e-12 s).
    CHECK(std::abs(t_sim - t_ref) <= s.event_tolerance + 1e-11);
  };
  check_against_reference(ConstantPush(), "constant push");
  check_against_reference(PdPress(), "PD + press");
}

// ======================================================================== free phase

TEST_CASE("ZeroTorqueFreeMotionConservesEnergyToFourthOrder") {
  // No torque, no gravity: the kinetic energy is a constant of motion. The surface x = 1 m is
  // out of reach (the finger is 0.17 m long), so the run stays free. Joint rates of 3-5 rad/s.
  const auto far = Constraint<1>::line(Vec2(1, 0), 1.0);
  Vec<6> x0;
  x0 << paper_start(), 3.0, -4.0, 5.0;
  auto drift = [&](double dt, int substeps) {
    SimSettings s;
    s.dt = dt;
    s.t_final = 0.5;
    s.substeps = substeps;
    const auto tr = Sim3(paper_chain(), far, s).simulate(x0, zero_torque);
    REQUIRE(tr.status == SimStatus::Ok);
    REQUIRE(tr.events.empty());
    const double T0 = kinetic(tr.samples.front());
    double d = 0;
    for (const auto& smp : tr.samples) d = std::max(d, std::abs(kinetic(smp) - T0) / T0);
    return d;
  };
  // Coarse steps (h = 10, 5, 2.5 ms), so the truncation error stands above round-off.
  const double d1 = drift(0.01, 1), d2 = drift(0.01, 2), d4 = drift(0.01, 4);
  const double d_default = drift(1e-3, 10);
  MESSAGE("relative energy drift: h = 10 ms: ", d1, ", 5 ms: ", d2, ", 2.5 ms: ", d4,
          "; default (0.1 ms): ", d_default);
  // RK4's energy error is O(h^4): halving h divides it by 16 (measured 16.5 and 16.3). The
  // window [12, 21] rejects a third-order (8x) or fifth-order (32x) behaviour.
  CHECK(d1 / d2 > 12);
  CHECK(d1 / d2 < 21);
  CHECK(d2 / d4 > 12);
  CHECK(d2 / d4 < 21);
  // At the default substep h = 0.1 ms the O(h^4) term is ~1e-16 (d4 / 25^4): round-off only,
  // a few hundred ulps over 500 samples of O(1e-3) J energies.
  CHECK(d_default < 1e-12);
}

// ======================================================================== impact

TEST_CASE("ImpactRemovesExactlyTheNormalVelocityAndMatchesADenseKktSolve") {
  const Chain<3>& c = paper_chain();
  const auto surface = paper_surface();
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<3> q = test::random_vector(3, -1.5, 1.5);
    const Vec<3> qd = test::random_vector(3, -3, 3);
    const Mat<1, 3> J = constraint_jacobian(c, surface, q);
    const double v_minus = (J * qd)(0);
    for (double e : {0.0, 0.3, 1.0}) {
      const auto im = apply_impact(c, surface, q, qd, e);
      REQUIRE(im.ok);
      const double v_plus = (J * im.thetadot)(0);
      // Round-off relative to the terms that cancel: |J| |thetadot|.
      const double scale = J.norm() * qd.norm();
      CHECK(std::abs(v_plus + e * v_minus) <= test::kRoundOff * scale);
      // Independent: [M J^T; J 0] [qd+; P] = [M qd-; -e J qd-] (impulse-momentum + Newton's law).
      const Mat<3, 3> M = c.mass_matrix(q);
      Mat<4, 4> K = Mat<4, 4>::Zero();
      K.topLeftCorner<3, 3>() = M;
      K.topRightCorner<3, 1>() = J.transpose();
      K.bottomLeftCorner<1, 3>() = J;
      Vec<4> rhs;
      rhs << M * qd, -e * v_minus;
      const Vec<4> sol = K.fullPivLu().solve(rhs);
      CHECK(rel_err(im.thetadot, sol.head<3>().eval()) <= test::kRoundOff * 1e2);  // condition of K ~ 1e2
      CHECK(std::abs(im.impulse[0] - sol[3]) <= test::kRoundOff * 1e2 * std::abs(sol[3]) + 1e-300);
      // Energy: T- - T+ = (1 - e^2)/2 v-^2 / (J M^-1 J^T), and the kinetic energies agree.
      const double T_minus = c.kinetic_energy(q, qd), T_plus = c.kinetic_energy(q, im.thetadot);
      CHECK(std::abs((T_minus - T_plus) - im.energy_loss) <= test::kRoundOff * T_minus);
      if (e == 1.0) CHECK(std::abs(im.energy_loss) <= test::kRoundOff * T_minus);
    }
  }
}

TEST_CASE("SimulatedTouchdownIsPlasticByDefaultAndBouncesWithRestitution") {
  SUBCASE("plastic") {
    const auto tr = Sim3(paper_chain(), paper_surface()).simulate(at_rest(paper_start()), ConstantPush());
    REQUIRE(tr.count(EventKind::Touchdown) == 1);
    const auto& e = *tr.first(EventKind::Touchdown);
    CHECK(e.phidot_before[0] > 0);  // approaching from the free side
    CHECK(std::abs(e.phidot_after[0]) <= test::kRoundOff * e.phidot_before[0]);
    CHECK(e.impulse[0] > 0);  // the fingertip presses during the impact
    CHECK(!e.bounced);
    CHECK(e.before.phase == Phase::Free);
    CHECK(e.after.phase == Phase::Contact);
    // The impact leaves theta unchanged (up to the projection of the bracketed posture).
    CHECK((e.after.theta - e.before.theta).norm() <= 1e-8);
    CHECK(std::abs(kinetic(e.before) - kinetic(e.after) - e.energy_loss) <= test::kRoundOff * kinetic(e.before));
    // After it, contact to the end.
    for (const auto& smp : tr.samples)
      if (smp.t > e.t) CHECK(smp.phase == Phase::Contact);
  }
  SUBCASE("restitution") {
    SimSettings s;
    s.restitution = 0.5;
    // The PD law pulls the fingertip back to the surface after each bounce.
    const auto tr = Sim3(paper_chain(), paper_surface(), s).simulate(at_rest(paper_start()), PdPress());
    REQUIRE(tr.status == SimStatus::Ok);
    const int n = tr.count(EventKind::Touchdown);
    MESSAGE("touchdowns with e = 0.5: ", n);
    REQUIRE(n >= 2);
    double v_prev = INFINITY;
    for (const auto& e : tr.events) {
      CHECK(e.kind == EventKind::Touchdown);
      CHECK(e.phidot_before[0] < v_prev);  // each bounce comes in slower
      v_prev = e.phidot_before[0];
      if (e.bounced)
        CHECK(std::abs(e.phidot_after[0] + 0.5 * e.phidot_before[0]) <= test::kRoundOff * e.phidot_before[0]);
    }
    // The sequence ends: the last impact is slower than min_bounce_velocity and plastic.
    CHECK(!tr.events.back().bounced);
    CHECK(tr.events.back().phidot_before[0] < s.min_bounce_velocity);
    CHECK(tr.samples.back().phase == Phase::Contact);
  }
}

// ======================================================================== contact phase

TEST_CASE("PhiStaysAtZeroDuringContact") {
  const auto surface = paper_surface();
  auto worst = [&](SimSettings s) {
    const auto tr = Sim3(paper_chain(), surface, s).simulate(at_rest(paper_start()), PdPress());
    REQUIRE(tr.status == SimStatus::Ok);
    REQUIRE(tr.count(EventKind::Touchdown) == 1);
    double phi = 0, phidot = 0;
    int in_contact = 0;
    for (const auto& smp : tr.samples)
      if (smp.phase == Phase::Contact) {
        ++in_contact;
        phi = std::max(phi, std::abs(smp.phi[0]));
        phidot = std::max(phidot, std::abs(smp.phidot[0]));
      }
    REQUIRE(in_contact > 30);  // contact from ~0.19 s to 0.6 s: 41 samples at the coarse dt = 10 ms
    return std::make_pair(phi, phidot);
  };
  SimSettings s;
  const auto projected = worst(s);
  s.project = false;
  const auto baumgarte = worst(s);
  MESSAGE("max |Phi|, |Phidot| in contact at the defaults: projected ", projected.first, ", ", projected.second,
          "; Baumgarte only ", baumgarte.first, ", ", baumgarte.second);
  // Projection: |Phi| <= projection_tolerance (1e-13 m) and Phidot at round-off of
  // |J| |thetadot| (~0.1 m * 10 rad/s * 1e-16).
  CHECK(projected.first <= s.projection_tolerance);
  CHECK(projected.second <= 1e-14);
  // Baumgarte alone at h = 0.1 ms: RK4's truncation error on the manifold is itself at
  // round-off (~1e-15 m measured); 1e-12 m leaves margin and is far below anything physical.
  CHECK(baumgarte.first <= 1e-12);
  CHECK(baumgarte.second <= 1e-10);
  // A coarse step (h = 10 ms) makes the drift visible: Baumgarte (alpha = 20/s) holds it down
  // against no stabilisation (measured 5e-5 m against 9e-4 m), and projection removes it.
  SimSettings coarse;
  coarse.dt = 0.01;
  coarse.substeps = 1;
  coarse.project = false;
  coarse.baumgarte_alpha = 0;
  const auto none = worst(coarse);
  coarse.baumgarte_alpha = 20;
  const auto stabilised = worst(coarse);
  coarse.project = true;
  const auto coarse_projected = worst(coarse);
  MESSAGE("coarse: none ", none.first, ", Baumgarte ", stabilised.first, ", projected ", coarse_projected.first);
  CHECK(stabilised.first < 0.2 * none.first);
  CHECK(coarse_projected.first <= coarse.projection_tolerance);
}

TEST_CASE("ContactForceIsTheMultiplierAlongTheSurfaceNormal") {
  const auto tr = Sim3(paper_chain(), paper_surface()).simulate(at_rest(paper_start()), PdPress());
  REQUIRE(tr.status == SimStatus::Ok);
  int n = 0;
  for (const auto& smp : tr.samples) {
    if (smp.phase == Phase::Free) {
      CHECK(smp.lambda[0] == 0);
      continue;
    }
    ++n;
    CHECK(smp.force.x() == smp.lambda[0]);  // f = (dPhi/dp)^T lambda with dPhi/dp = (1, 0)
    CHECK(smp.force.y() == 0);
    // lambda is the DAE's multiplier: eq. 4 holds with the recorded torque, M qdd + C + J^T lambda = tau,
    // where qdd satisfies the constraint at acceleration level (checked via contact_dynamics here).
    const Vec<6> x = (Vec<6>() << smp.theta, smp.thetadot).finished();
    const auto sol = contact_dynamics(paper_chain(), paper_surface(), x, smp.tau);
    // The recorded lambda includes the Baumgarte term, which is O(alpha^2 Phi) ~ 1e4 * 1e-13: tiny.
    CHECK(std::abs(smp.lambda[0] - sol.lambda[0]) <= 1e-8);
  }
  CHECK(n > 50);
  // The PD + press law settles at lambda ~ lambda_ref = 0.1 N, pressing.
  CHECK(tr.samples.back().lambda[0] > 0);
}

TEST_CASE("UnilateralContactLiftsOffWhenPulledAndBilateralFlagsThePull") {
  // Start on the surface at theta0 under press_pull_press. With the zero-order hold the
  // multiplier jumps with the torque, so here the pull appears at a control instant.
  SimSettings s;
  s.start_in_contact = true;
  s.t_final = 1.0;
  const auto x0 = at_rest(paper_theta0());

  s.contact_model = ContactModel::Bilateral;
  const auto bi = Sim3(paper_chain(), paper_surface(), s).simulate(x0, press_pull_press);
  REQUIRE(bi.status == SimStatus::Ok);
  CHECK(bi.events.empty());
  int pulling = 0;
  for (const auto& smp : bi.samples) {
    CHECK(smp.phase == Phase::Contact);
    CHECK(smp.pulling == (smp.lambda[0] < 0));
    pulling += smp.pulling;
  }
  CHECK(pulling > 0);
  CHECK(pulling == bi.pulling_samples);
  CHECK(bi.first_pull_time > 0.05);

  s.contact_model = ContactModel::Unilateral;
  const auto uni = Sim3(paper_chain(), paper_surface(), s).simulate(x0, press_pull_press);
  REQUIRE(uni.status == SimStatus::Ok);
  MESSAGE(uni.brief_report());
  REQUIRE(uni.count(EventKind::Liftoff) >= 1);
  const auto& lift = *uni.first(EventKind::Liftoff);
  // The two runs agree bit for bit until the liftoff, which is where the bilateral run starts
  // to pull: the first pulling sample.
  const int k = lift.step;
  CHECK(lift.t == k * s.dt);
  CHECK(bi.first_pull_time == lift.t);
  for (int j = 0; j <= k; ++j) CHECK(same_bits(uni.samples[j].theta, bi.samples[j].theta));
  // Free from then on: the fingertip leaves (Phi < 0 at the next grid sample), nothing pulls.
  CHECK(uni.samples[k].phase == Phase::Free);
  CHECK(uni.samples[k + 1].phi[0] < 0);
  CHECK(uni.pulling_samples == 0);
  for (const auto& smp : uni.samples)
    if (smp.phase == Phase::Contact) CHECK(smp.lambda[0] >= 0);
  // When the torque presses again, a new touchdown follows the liftoff.
  bool touchdown_after = false;
  for (const auto& e : uni.events) touchdown_after |= (e.kind == EventKind::Touchdown && e.t > lift.t);
  CHECK(touchdown_after);
}

TEST_CASE("UnilateralLiftoffInsideASubstepMatchesAFineReference") {
  // A constant torque J_Phi(theta0)^T (0.005, 0.05) N presses at first and slides the fingertip
  // along the surface; lambda falls through zero (near 0.47 s) by the motion alone, inside a
  // substep. Reference: from the bilateral run's last pressing grid sample, this file's own RK4
  // of the ideal DAE with h = 1e-7 s, the zero of lambda interpolated linearly.
  const Vec<3> tau = paper_chain().jacobian(paper_theta0()).transpose() * Vec2(0.005, 0.05);
  auto policy = [&](const Vec<6>&, double, int) { return tau; };
  SimSettings s;
  s.start_in_contact = true;
  const auto x0 = at_rest(paper_theta0());
  const auto bi = Sim3(paper_chain(), paper_surface(), s).simulate(x0, policy);
  s.contact_model = ContactModel::Unilateral;
  const auto uni = Sim3(paper_chain(), paper_surface(), s).simulate(x0, policy);
  REQUIRE(bi.status == SimStatus::Ok);
  REQUIRE(uni.status == SimStatus::Ok);
  REQUIRE(uni.count(EventKind::Liftoff) == 1);
  const auto& lift = *uni.first(EventKind::Liftoff);
  const int k = lift.step;
  REQUIRE(bi.samples[k].lambda[0] >= 0);
  REQUIRE(bi.samples[k + 1].lambda[0] < 0);
  CHECK(lift.t > k * s.dt);  // inside the interval, not at its grid points
  CHECK(lift.t < (k + 1) * s.dt);
  CHECK(lift.bracket <= s.event_tolerance);

  Vec<6> x;
  x << bi.samples[k].theta, bi.samples[k].thetadot;
  auto lambda_of = [&](const Vec<6>& y) { return contact_dynamics(paper_chain(), paper_surface(), y, tau).lambda[0]; };
  auto f = [&](const Vec<6>& y) { return contact_dynamics(paper_chain(), paper_surface(), y, tau).xdot; };
  const double h = 1e-7;
  double t = k * s.dt, l0 = lambda_of(x), t_ref = NAN;
  for (int j = 0; j < 20000 && std::isnan(t_ref); ++j) {
    const Vec<6> k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    const Vec<6> x1 = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    const double l1 = lambda_of(x1);
    if (l0 >= 0 && l1 < 0) t_ref = t + h * l0 / (l0 - l1);
    x = x1;
    l0 = l1;
    t += h;
  }
  REQUIRE(!std::isnan(t_ref));
  const double rate = (bi.samples[k + 1].lambda[0] - bi.samples[k].lambda[0]) / s.dt;
  MESSAGE("liftoff: t_sim = ", lift.t, ", t_ref = ", t_ref, ", diff = ", lift.t - t_ref, ", dlambda/dt = ", rate);
  // The 1e-9 s bracket, plus the error of the simulated state (RK4 at h = 0.1 ms, ~1e-13
  // relative as in the free-phase reference) seen through lambda: ~1e-11 N over |dlambda/dt|
  // ~ 0.2 N/s, ~5e-11 s (measured 7e-11 s). The interpolation over 1e-7 s adds < 1e-13 s.
  CHECK(std::abs(lift.t - t_ref) <= s.event_tolerance + 2e-10);
  // lambda at the located instant: zero to the bracket times its rate (|dlambda/dt| ~ 0.2 N/s).
  CHECK(std::abs(lift.before.lambda[0]) <= 1.0 * s.event_tolerance);
  CHECK(lift.after.phase == Phase::Free);
}

// ======================================================================== output and bookkeeping

TEST_CASE("SameInputsGiveBitIdenticalOutput") {
  SimSettings s;
  s.contact_model = ContactModel::Unilateral;
  const Sim3 sim(paper_chain(), paper_surface(), s);
  const auto a = sim.simulate(at_rest(paper_start()), PdPress());
  const auto b = sim.simulate(at_rest(paper_start()), PdPress());
  Sim3::TrajectoryT c;  // a reused trajectory gives the same too
  sim.prepare(c);
  sim.run(at_rest(paper_start()), ConstantPush(), c);
  sim.run(at_rest(paper_start()), PdPress(), c);
  REQUIRE(a.samples.size() == b.samples.size());
  REQUIRE(a.events.size() == b.events.size());
  REQUIRE(c.events.size() == a.events.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    CHECK(same_sample(a.samples[i], b.samples[i]));
    CHECK(same_sample(a.samples[i], c.samples[i]));
  }
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    CHECK(same_bits(a.events[i].t, b.events[i].t));
    CHECK(same_bits(a.events[i].impulse, b.events[i].impulse));
    CHECK(same_sample(a.events[i].after, b.events[i].after));
  }
}

TEST_CASE("PolicyIsCalledOncePerControlStepAndItsTorqueHeld") {
  SimSettings s;
  s.t_final = 0.05;
  int calls = 0;
  auto policy = [&](const Vec<6>&, double t, int k) {
    CHECK(t == k * s.dt);
    CHECK(k == calls);
    ++calls;
    return Command<3>{Vec<3>::Constant(1e-3 * k), k % 3};
  };
  const auto tr = Sim3(paper_chain(), paper_surface(), s).simulate(at_rest(paper_start()), policy);
  CHECK(calls == s.steps());
  for (int k = 0; k < s.steps(); ++k) {
    CHECK(tr.samples[k].tau[0] == 1e-3 * k);
    CHECK(tr.samples[k].controller == k % 3);
    CHECK(tr.samples[k].t == k * s.dt);
  }
  CHECK(tr.samples.back().tau == tr.samples[s.steps() - 1].tau);  // the last torque, still held
}

TEST_CASE("SwitchedPolicyTagsEachSampleWithTheActiveController") {
  SimSettings s;
  const int ks = switch_step(0.35, s.dt);
  auto policy = make_switched<3>(PdPress(), ConstantPush(), ks, 0, 1);
  const auto tr = Sim3(paper_chain(), paper_surface(), s).simulate(at_rest(paper_start()), policy);
  REQUIRE(tr.status == SimStatus::Ok);
  for (int k = 0; k < s.steps(); ++k) CHECK(tr.samples[k].controller == (k < ks ? 0 : 1));
  CHECK(tr.samples[ks].tau == ConstantPush().tau);
}

TEST_CASE("FailuresAreAStatusWithNaNSamplesAfterThem") {
  SimSettings s;
  auto nan_after = [](const Vec<6>&, double, int k) { return Vec<3>(k < 10 ? Vec<3>::Zero() : Vec<3>::Constant(NAN)); };
  const auto tr = Sim3(paper_chain(), paper_surface(), s).simulate(at_rest(paper_start()), nan_after);
  CHECK(tr.status == SimStatus::NonFiniteTorque);
  CHECK(tr.steps_completed == 10);
  CHECK(std::isnan(tr.samples[11].t));
  CHECK(std::isnan(tr.samples.back().theta[0]));

  s.max_events = 0;  // no room for the touchdown
  const auto full = Sim3(paper_chain(), paper_surface(), s).simulate(at_rest(paper_start()), ConstantPush());
  CHECK(full.status == SimStatus::TooManyEvents);
  CHECK(full.steps_completed < s.steps());
}

TEST_CASE("TimeOrderedRowsInsertTheEventInstants") {
  const auto tr = Sim3(paper_chain(), paper_surface()).simulate(at_rest(paper_start()), ConstantPush());
  const auto rows = tr.time_ordered();
  CHECK(rows.size() == tr.samples.size() + 2 * tr.events.size());
  for (std::size_t i = 1; i < rows.size(); ++i) CHECK(rows[i].t >= rows[i - 1].t);
  int contact_rows_at_event = 0;
  for (const auto& r : rows) contact_rows_at_event += (r.t == tr.contact_time());
  CHECK(contact_rows_at_event == 2);
}

TEST_CASE("RunTimeSizedSimulatorAgreesWithTheFixedSizeOne") {
  // HybridSimulator<Dynamic, Dynamic> is what the Python module runs: the same events and
  // states as HybridSimulator<3, 1>, to round-off. Eigen's fixed and dynamic kernels order sums
  // differently, so bit equality is not expected; the difference (measured 7e-13) is round-off
  // amplified over 600 steps and one event. 1e-10 leaves margin for other compilers and flags
  // while any real discrepancy (a different hold, event or stage) is 1e-4 or more.
  const Chain<Dynamic> chain_x(ChainParams::paper());
  const auto surface_x = Constraint<Dynamic>::paper_surface();
  const HybridSimulator<Dynamic, Dynamic> sim_x(chain_x, surface_x);
  const auto fixed = Sim3(paper_chain(), paper_surface()).simulate(at_rest(paper_start()), PdPress());
  const VecX x0 = at_rest(paper_start());
  const auto dyn = sim_x.simulate(x0, [](const VecX& x, double t, int k) { return VecX(PdPress()(Vec<6>(x), t, k)); });
  REQUIRE(dyn.status == SimStatus::Ok);
  REQUIRE(dyn.events.size() == fixed.events.size());
  // Both located times lie in [root, root + event_tolerance] of nearly the same root.
  CHECK(std::abs(dyn.contact_time() - fixed.contact_time()) <= SimSettings().event_tolerance);
  double worst = 0;
  for (std::size_t i = 0; i < fixed.samples.size(); ++i) {
    CHECK(dyn.samples[i].phase == fixed.samples[i].phase);
    worst = std::max(worst, rel_err(dyn.samples[i].thetadot, fixed.samples[i].thetadot));
    worst = std::max(worst, std::abs(dyn.samples[i].lambda[0] - fixed.samples[i].lambda[0]));
  }
  MESSAGE("fixed vs dynamic: worst difference ", worst);
  CHECK(worst <= 1e-10);
}
