// ns per call of the model's M, C, F (free dynamics) and the analytic Jacobians, for n = 3, 6, 12
// at compile-time size, and n = 3 at run-time size for comparison.
//   build/bench/benchmarks/bench_model
#include <cstdio>

#include "bench_timer.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/numdiff.hpp"

using namespace finger_lq;
using finger_lq::bench::do_not_optimize;
using finger_lq::bench::median_ns_per_call;

namespace {
template <int N>
void run(const char* label, int n) {
  const Chain<N> chain(N == 3 ? ChainParams::paper() : ChainParams::uniform(n));
  const auto line = Constraint<1>::line(Vec2(1, 0), 0.05);
  Vec<state_dim(N)> x(2 * n);
  for (int i = 0; i < 2 * n; ++i) x[i] = 0.1 * (i + 1);
  Vec<N> u = Vec<N>::Constant(n, 0.01);
  const Vec<N> q = x.head(n), qd = x.tail(n);
  Mat<state_dim(N), state_dim(N)> Fx(2 * n, 2 * n);
  Mat<state_dim(N), N> Fu(2 * n, n);
  const double t_M = median_ns_per_call([&] { do_not_optimize(chain.mass_matrix(q)); });
  const double t_C = median_ns_per_call([&] { do_not_optimize(chain.coriolis(q, qd)); });
  const double t_F = median_ns_per_call([&] { do_not_optimize(free_dynamics(chain, x, u)); });
  const double t_J = median_ns_per_call([&] {
    do_not_optimize(free_dynamics(chain, x, u, &Fx, &Fu));
    do_not_optimize(Fx);
  });
  const double t_K = median_ns_per_call([&] { do_not_optimize(contact_dynamics(chain, line, x, u).lambda); });
  const double t_fd = median_ns_per_call(
      [&] {
        MatX a, b;
        free_dynamics_numdiff(chain, x, u, &a, &b);
        do_not_optimize(a);
      },
      7);
  std::printf("| %-12s | %6.0f | %6.0f | %6.0f | %9.0f | %8.0f | %10.0f |\n", label, t_M, t_C, t_F, t_J, t_K, t_fd);
}
}  // namespace

int main() {
  std::printf(
      "| chain        | M [ns] | C [ns] | F [ns] | F,F_x,F_u [ns] | contact DAE [ns] | numdiff F_x,F_u [ns] |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  run<3>("n=3 (fixed)", 3);
  run<6>("n=6 (fixed)", 6);
  run<12>("n=12 (fixed)", 12);
  run<Dynamic>("n=3 (Dynamic)", 3);
  run<Dynamic>("n=12 (Dynamic)", 12);
  return 0;
}
