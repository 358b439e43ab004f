// ns per call of the model's M, C, F (free dynamics) and the analytic Jacobians, for n = 3, 6, 12
// at compile-time size, and n = 3 at run-time size for comparison.
//   build/bench/benchmarks/bench_model
// With --batch K: the n = 3 (fixed) calls M, C, F and F with its Jacobians looped over K random states
// (theta uniform in +/- pi, thetadot in +/- 5 rad/s, u in +/- 0.5 N m), each result stored into an output
// array, in ns per state: the C++ twin of the Python batched calls (benchmarks/bench_batch.py).
//   build/bench/benchmarks/bench_model --batch 10000
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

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

//! The batched loops of the n = 3 chain over K random states, ns per state, one line of key=value pairs.
void run_batch(long K) {
  const Chain<3> chain(ChainParams::paper());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-5, 5), torque(-0.5, 0.5);
  std::vector<Vec<6>> x(static_cast<std::size_t>(K));
  std::vector<Vec<3>> u(static_cast<std::size_t>(K));
  for (long k = 0; k < K; ++k) {
    for (int i = 0; i < 3; ++i) x[k][i] = angle(rng), x[k][3 + i] = rate(rng), u[k][i] = torque(rng);
  }
  std::vector<double> out(static_cast<std::size_t>(K) * 6 * 9);  // room for the largest result per state
  const auto per_state = [&](auto&& f) {
    return median_ns_per_call([&] {
             for (long k = 0; k < K; ++k) f(k, out.data() + k * 54);
             do_not_optimize(out.data());
           },
           7) /
           static_cast<double>(K);
  };
  const double t_M = per_state([&](long k, double* o) {
    Eigen::Map<Mat<3, 3>> M(o);
    M = chain.mass_matrix(Vec<3>(x[k].head<3>()));
  });
  const double t_C = per_state([&](long k, double* o) {
    Eigen::Map<Vec<3>> C(o);
    C = chain.coriolis(Vec<3>(x[k].head<3>()), Vec<3>(x[k].tail<3>()));
  });
  const double t_F = per_state([&](long k, double* o) {
    Eigen::Map<Vec<6>> xdot(o);
    xdot = free_dynamics(chain, x[k], u[k]);
  });
  Mat<6, 6> A;
  Mat<6, 3> B;
  const double t_J = per_state([&](long k, double* o) {
    Eigen::Map<Vec<6>> xdot(o);
    Eigen::Map<Mat<6, 6>> Fx(o + 6);
    Eigen::Map<Mat<6, 3>> Fu(o + 42);
    xdot = free_dynamics(chain, x[k], u[k], &A, &B);
    Fx = A;
    Fu = B;
  });
  std::printf("K=%ld M_ns=%.1f C_ns=%.1f F_ns=%.1f FJ_ns=%.1f\n", K, t_M, t_C, t_F, t_J);
}

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--batch") == 0) {
    run_batch(std::atol(argv[2]));
    return 0;
  }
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
