// A fixed-rate control loop that embeds the engine: every control period dt the controller
// reads the state, computes a torque, and the plant advances one period. Here the plant is the
// engine's hybrid simulator (free motion, the impact at touchdown, contact on the surface
// x = 0), standing in for the hardware; on a robot, `plant.step` is replaced by sending tau and
// reading the sensors.
//
// The controller is a stand-in for the paper's pair (the lead swaps in the real ones): a PD law
// to the contact posture theta0 (controller 0), switched at t_s = 350 ms, before contact, to
// the same PD law plus the force-production torque u0 = J_Phi(theta0)^T lambda0 (controller 1),
// the structure of the paper's "switch before contact".
//
// After setup nothing allocates: the loop runs with Eigen's allocation check armed
// (EIGEN_RUNTIME_NO_MALLOC: an Eigen allocation aborts) and its log goes into storage sized
// before the loop. Exit status 0 when the run completes, touches down and presses.
//
//   control_loop [--realtime]     --realtime paces the loop with the wall clock (sleep_until)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>
#include <vector>

#include "finger_lq/sim/hybrid_simulator.hpp"

using namespace finger_lq;

namespace {

constexpr double kDeg = M_PI / 180;

//! The stand-in controller: allocation-free, fixed size.
struct PdForceController {
  Vec<3> theta_ref;      // posture reference [rad] (3)
  Vec<3> u0;             // force-production torque J_Phi(theta0)^T lambda0 [N m] (3)
  double kp = 0.05;      // [N m / rad]
  double kd = 0.004;     // [N m s / rad]
  int k_switch = 0;      // first step of controller 1

  Command<3> compute(const Vec<6>& x, int k) const noexcept {
    Command<3> c;
    c.tau = kp * (theta_ref - x.head<3>()) - kd * x.tail<3>();
    c.controller = k < k_switch ? 0 : 1;
    if (c.controller == 1) c.tau += u0;
    return c;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const bool realtime = argc > 1 && std::strcmp(argv[1], "--realtime") == 0;

  // ---- setup (allocates)
  const Chain<3> chain(ChainParams::paper());
  const Constraint<1> surface = Constraint<1>::paper_surface();
  SimSettings settings;  // dt = 1 ms, 10 RK4 substeps, t_final = 0.6 s, plastic, bilateral
  const HybridSimulator<3, 1> plant(chain, surface, settings);

  const Vec<3> theta0(60 * kDeg, 30 * kDeg, std::acos(-0.6) - 90 * kDeg);  // on x = 0 (problem.md)
  const double lambda0 = 0.1;                                               // [N]
  PdForceController controller;
  controller.theta_ref = theta0;
  controller.u0 = constraint_jacobian(chain, surface, theta0).transpose() * Vec<1>(lambda0);
  controller.k_switch = switch_step(0.35, settings.dt);

  Vec<6> x0;
  x0 << 78.41 * kDeg, 28.04 * kDeg, 28.09 * kDeg, 0, 0, 0;  // at rest, 4 cm from the surface
  auto state = plant.initial_state(x0);

  const int steps = plant.steps();
  std::vector<Sample<3, 1>> log(static_cast<std::size_t>(steps) + 1);
  for (auto& s : log) s.reset(3, 1);
  HybridSimulator<3, 1>::Events events;
  events.reserve(static_cast<std::size_t>(settings.max_events));
  SimStatus status = SimStatus::Ok;

  // ---- the loop (no allocation)
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(settings.dt));
  auto next_tick = clock::now();
  const auto t_start = clock::now();
  Eigen::internal::set_is_malloc_allowed(false);
  Command<3> cmd;
  for (int k = 0; k < steps && status == SimStatus::Ok; ++k) {
    cmd = controller.compute(state.x, k);                            // read the state, compute tau
    status = plant.begin_interval(state, cmd.tau, cmd.controller, events);
    plant.sample(state, cmd.tau, cmd.controller, log[static_cast<std::size_t>(k)]);
    if (status == SimStatus::Ok)
      status = plant.integrate_interval(state, cmd.tau, cmd.controller, events);  // the plant: one period
    if (realtime) {
      next_tick += period;
      std::this_thread::sleep_until(next_tick);
    }
  }
  if (status == SimStatus::Ok) plant.sample(state, cmd.tau, cmd.controller, log.back());
  Eigen::internal::set_is_malloc_allowed(true);
  const double wall = std::chrono::duration<double>(clock::now() - t_start).count();

  // ---- report (allocates freely)
  std::printf("control loop: %d steps of %.3g s, %s, %.3f ms wall (%s)\n", steps, settings.dt, to_string(status),
              1e3 * wall, realtime ? "paced" : "as fast as possible");
  std::printf("%8s %6s %4s %10s %10s %10s %10s %11s\n", "t [s]", "phase", "ctl", "theta1", "theta2", "theta3",
              "Phi [m]", "lambda [N]");
  for (std::size_t k = 0; k < log.size(); k += 50) {
    const auto& s = log[k];
    std::printf("%8.3f %6s %4d %10.4f %10.4f %10.4f %10.2e %11.5f\n", s.t, to_string(s.phase), s.controller,
                s.theta[0] / kDeg, s.theta[1] / kDeg, s.theta[2] / kDeg, s.phi[0], s.lambda[0]);
  }
  for (const auto& e : events)
    std::printf("%s at t = %.9f s: impulse %.6g N s, normal velocity %.6g -> %.3g m/s\n", to_string(e.kind), e.t,
                e.impulse[0], e.phidot_before[0], e.phidot_after[0]);
  const auto& last = log.back();
  const double err_deg = (last.theta - theta0).cwiseAbs().maxCoeff() / kDeg;
  std::printf("final: lambda = %.5f N, max posture error %.3f deg\n", last.lambda[0], err_deg);

  const bool touched = !events.empty() && events.front().kind == EventKind::Touchdown;
  const bool switched_before_contact = touched && controller.k_switch * settings.dt < events.front().t;
  if (status != SimStatus::Ok || !touched || !(last.lambda[0] > 0)) {
    std::fprintf(stderr, "control_loop: expected a completed run that touches down and presses\n");
    return 1;
  }
  if (!switched_before_contact) std::printf("note: contact came before the switch\n");
  return 0;
}
