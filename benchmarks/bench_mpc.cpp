// Compute time of the free phase's re-plans (issue 15, item 4: free_phase.replan_every) on the paper's task, against
// the 1 ms control period: the task's own stages (contact design, free-phase plan, then the simulation with the
// re-planning law), run `runs` times per setting, every re-plan's wall time pooled; p50, p99 (nearest rank) and max.
// Linked against the library's compiled engine (as the CLI runs it), not the header-only -march=native one.
//   build/bench/benchmarks/bench_mpc [runs]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "task/contact_design_stage.hpp"
#include "task/free_phase_mpc.hpp"
#include "task/free_phase_stage.hpp"
#include "task/simulation_stage.hpp"
#include "task/task_setting.hpp"

using namespace finger_lq;

namespace {

double rank(const std::vector<double>& sorted, double p) {
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(i, 1)) - 1];
}

void row(int every, int iterations, int runs) {
  TaskConfig cfg = TaskConfig::paper();
  cfg.free_replan_every = every;
  cfg.free_replan_iterations = iterations;
  cfg.validate();
  const TaskProgress progress;
  std::vector<double> seconds, cpu;
  int max_rollouts = 0;
  int replans = 0, iterations_total = 0, failed = 0;
  double final_lambda = 0, posture = 0, peak = 0;
  for (int run = 0; run < runs; ++run) {
    const detail::TaskSetting<3> s(cfg);
    detail::StageReporter report(progress);
    TaskResult res;
    const auto contact = detail::design_contact(s, report, res.summary);
    detail::FreePhaseProblem<3> problem(s, contact.design.linearisation.x0);
    detail::plan_free_phase(problem, s, report, res);
    detail::FreePhaseMpc<3> mpc(problem.solver, every, iterations);
    const Trajectory<3, 1> traj = detail::simulate_tap(s, mpc, contact, report);
    seconds.insert(seconds.end(), mpc.seconds().begin(), mpc.seconds().end());
    cpu.insert(cpu.end(), mpc.cpu_seconds().begin(), mpc.cpu_seconds().end());
    for (int r : mpc.rollouts()) max_rollouts = std::max(max_rollouts, r);
    replans = mpc.replans();
    iterations_total = mpc.iterations();
    failed = mpc.failed();
    const auto& last = traj.samples.back();
    final_lambda = last.lambda[0];
    posture = (last.theta - cfg.theta0).cwiseAbs().maxCoeff() * 180 / M_PI;
    peak = 0;
    for (const auto& x : traj.samples)
      if (x.phase == Phase::Contact) peak = std::max(peak, x.lambda[0]);
  }
  std::sort(seconds.begin(), seconds.end());
  std::sort(cpu.begin(), cpu.end());
  const double us = 1e6, period_us = cfg.dt * us;
  const auto over = [&](const std::vector<double>& v) {
    return static_cast<int>(std::count_if(v.begin(), v.end(), [&](double t) { return t > cfg.dt; }));
  };
  std::printf("| %5d | %10d | %4d x %3d | %5.2f | %3d | %7.1f / %7.1f / %7.1f | %7.1f / %7.1f / %7.1f | %4d / %4d | "
              "%6.3f | %.6f | %.4f | %.4f |\n",
              every, iterations, runs, replans, static_cast<double>(iterations_total) / std::max(1, replans),
              max_rollouts, rank(seconds, 0.5) * us, rank(seconds, 0.99) * us, seconds.back() * us, rank(cpu, 0.5) * us,
              rank(cpu, 0.99) * us, cpu.back() * us, over(seconds), over(cpu), rank(seconds, 0.99) * us / period_us,
              final_lambda, peak, posture);
  if (failed) std::printf("  (%d failed re-plans in the last run)\n", failed);
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 20;
  std::printf("paper task (apps/paper.yaml), free_phase.replan_every / replan_iterations; re-plan wall time [us], "
              "control period 1000 us\n");
  std::printf("| every | iterations | runs x replans | iters/replan | max rollouts | wall p50 / p99 / max [us] | "
              "thread CPU p50 / p99 / max [us] | over the period: wall / CPU | wall p99/period | final lambda [N] | "
              "peak [N] | posture [deg] |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int iterations : {1, 2, 3, 5}) row(10, iterations, runs);
  row(1, 1, std::max(1, runs / 10));
  row(1, 2, std::max(1, runs / 10));
  row(50, 1, runs);
  return 0;
}
