// The README's C++ example (python/tests/test_readme_examples.py keeps the two equal), built by
// ctest as an outside project against the installed package: the paper's task through the
// compiled library (n = 3), and a 5-link chain from the headers alone.
#include <finger_lq/finger_lq.hpp>

#include <cmath>
#include <cstdio>

int main() {
  using namespace finger_lq;
  // The paper's tapping task: the contact design, the free-phase iLQR and the simulation.
  const TaskResult result = run_task(TaskConfig::paper());
  const TaskSummary& s = result.summary;
  std::printf("finger_lq %s: contact at %.4f s, lambda %.4f N at %.1f s, posture error %.4f deg\n", version,
              s.contact_time, s.final_lambda, result.config.t_final, s.final_posture_error_deg);

  // Any other chain works from the headers alone: a uniform 5-link finger at rest, pushed by 0.01 N m.
  const Chain<5> chain(ChainParams::uniform(5));
  const Vec<10> xdot = free_dynamics(chain, Vec<10>::Zero(), Vec<5>::Constant(0.01));
  std::printf("5 links: thetaddot = (%.3f, %.3f, %.3f, %.3f, %.3f) rad/s^2\n", xdot[5], xdot[6], xdot[7], xdot[8],
              xdot[9]);

  // The paper's equilibrium lies on the surface x = 0 (docs/reference_problem.md §3).
  const Vec<3> theta0 = TaskConfig::paper().theta0;
  const double px = Chain<3>(ChainParams::paper()).fingertip(theta0).x();
  return result.ok() && std::abs(s.final_lambda - 0.1) < 1e-3 && xdot.allFinite() && std::abs(px) < 1e-12 ? 0 : 1;
}
