// A fixed-rate control loop that embeds the engine as a robot controller would.
//
// Setup (allocates, once): the paper's two controllers are designed with the engine itself,
//  - the contact controller of Theorem 2 at the equilibrium theta0, lambda0 (eqs. 19-31), and
//  - the free-phase plan of Theorem 1 (iLQR, eq. 53, with the surface-clearance penalty) and its
//    time-varying feedback law u_k - K_k (x - x_k),
// with the numbers of TaskConfig::paper() (the reference problem, docs/reference_problem.md).
//
// The loop (allocation-free): every control period dt = 1 ms it reads the state, computes the
// torque with the iLQR law before the switch (350 ms) and the Theorem 2 law after it, and the
// plant advances one period. The plant is the engine's hybrid simulator (free motion, the impact
// at touchdown, contact on the surface x = 0), standing in for the hardware: on a robot,
// `begin_interval` / `integrate_interval` are replaced by sending tau and reading the sensors.
// Its log and timings go into storage sized before the loop, and it counts the heap allocations
// made inside it (the tests' counting malloc, cpp/tests/support/allocation_counter.hpp): there must
// be none.
//
// It prints the per-step compute time of each controller (median, max), the contact, and the final
// force and posture. Exit status 0 when the loop made no heap allocation and the tap succeeds:
// touchdown after the switch, lambda within 1e-3 N of lambda0 at the end, every joint within
// 0.01 deg of theta0, and no pulling (lambda < 0) in contact (the tolerances cpp/tests/test_task.cpp holds run_task to).
//
//   control_loop [--realtime]     --realtime paces the loop with the wall clock (sleep_until)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>
#include <vector>

#include "finger_lq/finger_lq.hpp"
#include "support/allocation_counter.hpp"

using namespace finger_lq;

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

struct Timing {
  double median_us = 0, max_us = 0;
  int count = 0;
};

Timing summarise(std::vector<double> t) {  // after the loop: may allocate
  Timing s;
  s.count = static_cast<int>(t.size());
  if (t.empty()) return s;
  std::sort(t.begin(), t.end());
  s.median_us = 1e6 * t[t.size() / 2];
  s.max_us = 1e6 * t.back();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const bool realtime = argc > 1 && std::strcmp(argv[1], "--realtime") == 0;
  const TaskConfig task = TaskConfig::paper();
  const int n = 3;

  // ---- setup (allocates): the paper's controllers, designed once
  const Chain<3> chain(task.chain);
  const Constraint<1> surface = Constraint<1>::line(task.surface_normal, task.surface_offset);
  const int k_contact = task.step_of(task.t_contact), k_switch = task.step_of(task.t_switch);
  const int steps = task.steps_total();

  // Theorem 2 on the switch-to-end window (run_task's default).
  ConstrainedLqSettings lq = ConstrainedLqSettings::paper(n, 1, task.dt, steps - k_switch);
  lq.P = task.dt * task.contact_r1 * MatX::Identity(1, 1);
  lq.R = task.dt * task.contact_r2 * MatX::Identity(n, n);
  lq.Qf = task.contact_qf * MatX::Identity(2 * n, 2 * n);
  lq.lambda_ref = VecX::Constant(1, *task.lambda_ref);
  const Vec<3> theta0 = task.theta0;
  const auto design = design_constrained_lq(chain, surface, theta0, Vec<1>(task.lambda0), lq);
  const ConstrainedLqController<3, 1> contact_law(design);

  // Theorem 1: the free-phase plan to x* = (theta0, 0) and its feedback law.
  const EulerChainModel<3> model(chain);
  const auto cost = QuadraticCost<6, 3>::terminal_and_effort(design.linearisation.x0, task.free_r, task.free_qf);
  IlqrSettings is;
  is.mode = task.free_mode;
  is.max_iterations = task.free_max_iterations;
  Ilqr<3> solver(model, cost, task.dt, k_contact, is);
  const SurfaceClearance<3, 1> clearance(chain, surface, task.free_clearance, task.dt, k_contact);
  solver.set_running_penalty(&clearance);
  Vec<6> x0;
  x0 << task.theta_start, task.thetadot_start;
  const auto& plan = solver.solve(x0);
  if (!plan.converged()) {
    std::fprintf(stderr, "control_loop: the free-phase plan did not converge: %s\n", plan.brief_report().c_str());
    return 1;
  }
  const IlqrPolicy<3> free_law(plan);

  // The plant and the loop's storage.
  SimSettings ss;
  ss.dt = task.dt;
  ss.substeps = task.substeps;
  ss.t_final = task.t_final;
  const HybridSimulator<3, 1> plant(chain, surface, ss);
  auto state = plant.initial_state(x0);
  std::vector<Sample<3, 1>> log(static_cast<std::size_t>(steps) + 1);
  for (auto& s : log) s.reset(3, 1);
  HybridSimulator<3, 1>::Events events;
  events.reserve(static_cast<std::size_t>(ss.max_events));
  std::vector<double> free_times, contact_times;  // per-step compute time [s]
  free_times.reserve(static_cast<std::size_t>(steps));
  contact_times.reserve(static_cast<std::size_t>(steps));
  SimStatus status = SimStatus::Ok;

  // ---- the 1 kHz loop (no allocation)
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(task.dt));
  auto next_tick = Clock::now();
  const auto t_start = Clock::now();
  const test::AllocationWindow allocations;
  Vec<3> tau = Vec<3>::Zero();
  int controller = 0;
  for (int k = 0; k < steps && status == SimStatus::Ok; ++k) {
    const auto t0 = Clock::now();
    controller = k < k_switch ? 0 : 1;
    if (controller == 0)
      free_law.feedback(state.x, k, tau);  // Theorem 1's law: u_k - K_k (x - x_k)
    else
      tau = contact_law.compute(state.x, k - k_switch);  // Theorem 2's law (eq. 24)
    (controller == 0 ? free_times : contact_times).push_back(seconds(Clock::now() - t0));
    status = plant.begin_interval(state, tau, controller, events);
    plant.sample(state, tau, controller, log[static_cast<std::size_t>(k)]);
    if (status == SimStatus::Ok) status = plant.integrate_interval(state, tau, controller, events);
    if (realtime) {
      next_tick += period;
      std::this_thread::sleep_until(next_tick);
    }
  }
  if (status == SimStatus::Ok) plant.sample(state, tau, controller, log.back());
  const long loop_allocations = allocations.made();
  const double wall = seconds(Clock::now() - t_start);

  // ---- report (allocates freely)
  const Timing tf = summarise(free_times), tc = summarise(contact_times);
  std::printf("control loop: %d steps of %.3g s, %s, %.3f ms wall (%s)\n", steps, task.dt, to_string(status),
              1e3 * wall, realtime ? "paced" : "as fast as possible");
  std::printf("heap allocations in the loop: %ld\n", loop_allocations);
  std::printf(
      "compute per step: iLQR law median %.3f us, max %.3f us (%d steps); Theorem 2 law median %.3f us, "
      "max %.3f us (%d steps)\n",
      tf.median_us, tf.max_us, tf.count, tc.median_us, tc.max_us, tc.count);
  const HybridSimulator<3, 1>::Event* touchdown = nullptr;
  for (const auto& e : events)
    if (e.kind == EventKind::Touchdown && !touchdown) touchdown = &e;
  int pulling = 0;
  for (const auto& s : log)
    if (s.phase == Phase::Contact && s.lambda[0] < 0) ++pulling;
  const auto& last = log.back();
  const double err_deg = (last.theta - theta0).cwiseAbs().maxCoeff() * 180 / M_PI;
  if (touchdown)
    std::printf("contact: touchdown at %.4f s (switch at %.3f s), impulse %.3g N s, approach %.3g m/s\n", touchdown->t,
                task.t_switch, touchdown->impulse[0], touchdown->phidot_before[0]);
  else
    std::printf("contact: none\n");
  std::printf("final (t = %.3f s): lambda = %.5f N (target %.3g), max posture error %.4f deg, pulling samples %d\n",
              last.t, last.lambda[0], task.lambda0, err_deg, pulling);

  // Success is the tap, not the solvers' statuses.
  const bool ok = status == SimStatus::Ok && touchdown && touchdown->t > task.t_switch &&
                  last.phase == Phase::Contact && std::abs(last.lambda[0] - task.lambda0) < 1e-3 && err_deg < 0.01 &&
                  pulling == 0;
  if (loop_allocations != 0) {
    std::fprintf(stderr, "control_loop: the loop made %ld heap allocations (expected none)\n", loop_allocations);
    return 1;
  }
  if (!ok) {
    std::fprintf(stderr,
                 "control_loop: the tap did not succeed (touchdown after the switch, lambda within 1e-3 N "
                 "of lambda0, posture within 0.01 deg, no pulling)\n");
    return 1;
  }
  return 0;
}
