#pragma once
// A small timing harness for the benchmark programs: median of repeated batches, in ns per call.
// Timings are figures for BENCHMARKS.md, never assertions (these machines are shared and noisy).
#include <algorithm>
#include <chrono>
#include <vector>

namespace finger_lq::bench {

//! Keeps the optimiser from discarding a computed value.
template <class T>
inline void do_not_optimize(const T& value) {
  asm volatile("" : : "r,m"(value) : "memory");
}

//! Makes the optimiser assume `value` may have changed (its address escapes into a memory
//! clobber), so work that depends on it is not hoisted out of a timing loop.
template <class T>
inline void clobber(T& value) {
  asm volatile("" : : "g"(&value) : "memory");
}

//! Median over `batches` batches of the mean time per call of `fn` [ns]; each batch runs long
//! enough (~min_batch_s) to swamp the clock's resolution.
template <class Fn>
double median_ns_per_call(Fn&& fn, int batches = 15, double min_batch_s = 0.02) {
  using clock = std::chrono::steady_clock;
  long calls = 1;
  for (;;) {  // calibrate the batch length
    const auto t0 = clock::now();
    for (long i = 0; i < calls; ++i) fn();
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    if (s >= min_batch_s || calls > (1L << 30)) break;
    calls *= 2;
  }
  std::vector<double> per_call;
  for (int b = 0; b < batches; ++b) {
    const auto t0 = clock::now();
    for (long i = 0; i < calls; ++i) fn();
    per_call.push_back(std::chrono::duration<double, std::nano>(clock::now() - t0).count() / calls);
  }
  std::nth_element(per_call.begin(), per_call.begin() + per_call.size() / 2, per_call.end());
  return per_call[per_call.size() / 2];
}

}  // namespace finger_lq::bench
