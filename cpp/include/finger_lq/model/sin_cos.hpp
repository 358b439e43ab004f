#pragma once
//! sin and cos of one angle together, inline, for the link angles of the chain (Chain::fast_link_trig, which the
//! free dynamics use; Chain::link_trig keeps libm's values for the contact functions).
//!
//! Not in the paper. Every evaluation of M, C, G and their derivatives starts from the sines and cosines of the
//! n absolute link angles, and the solvers evaluate the model at every node of every rollout: libm's sincos was
//! the largest single function in the iLQR's profile (13 % of the paper's free-phase solve, ~18 ns a call through
//! the shared library, BENCHMARKS.md). This is Cephes' sin/cos (S. L. Moshier, Methods and Programs for
//! Mathematical Functions, 1989; `sin.c`): the octant by 4/pi, a three-part Cody-Waite reduction by pi/4 and
//! degree-6 minimax polynomials of z^2 on [-pi/4, pi/4], both evaluated (sincos needs both), the octant only
//! choosing signs and which is which; so no branch depends on the angle but its sign and size. Cephes documents a
//! peak relative error of 2.2e-16 for |x| <= 1.07e9 (its test against extended precision); test_chain checks it
//! against libm. Outside that range, and for NaN and infinities, it returns libm's values.
#include <cmath>

#include "finger_lq/fwd.hpp"

namespace finger_lq::detail {

inline void sin_cos(Scalar x, Scalar& s, Scalar& c) {
  // Cephes' constants: pi/4 = DP1 + DP2 + DP3, DP1 and DP2 short enough that y DP1 and y DP2 are exact for y < 2^30.
  constexpr Scalar kDP1 = 7.85398125648498535156e-1, kDP2 = 3.77489470793079817668e-8,
                   kDP3 = 2.69515142907905952645e-15;
  constexpr Scalar kFourOverPi = 1.27323954473516268615;
  constexpr Scalar kLossThreshold = 1.073741824e9;  // 2^30: beyond it the reduction loses bits (Cephes' lossth)
  const Scalar ax = std::abs(x);
  if (!(ax <= kLossThreshold)) {  // also NaN
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  // The octant floor(|x| 4/pi) by truncation (|x| >= 0; < 2^31 here): std::floor is a libm call without SSE4.1.
  long j = static_cast<long>(ax * kFourOverPi);
  j += j & 1;  // to the even octant boundary: z in [-pi/4, pi/4]
  const Scalar y = static_cast<Scalar>(j);
  const Scalar z = ((ax - y * kDP1) - y * kDP2) - y * kDP3;
  const Scalar zz = z * z;
  const Scalar ps =
      z + z * zz *
              (((((1.58962301576546568060e-10 * zz - 2.50507477628578072866e-8) * zz + 2.75573136213857245213e-6) * zz -
                 1.98412698295895385996e-4) *
                    zz +
                8.33333333332211858878e-3) *
                   zz -
               1.66666666666666307295e-1);
  const Scalar pc =
      1 - Scalar(0.5) * zz +
      zz * zz *
          (((((-1.13585365213876817300e-11 * zz + 2.08757008419747316778e-9) * zz - 2.75573141792967388112e-7) * zz +
             2.48015872888517045348e-5) *
                zz -
            1.38888888888730564116e-3) *
               zz +
           4.16666666666665929218e-2);
  // |x| = j pi/4 + z, j in {0, 2, 4, 6} mod 8: sin |x| = ps, pc, -ps, -pc and cos |x| = pc, -ps, -pc, ps.
  const bool swap = (j & 2) != 0;
  Scalar sv = swap ? pc : ps;
  Scalar cv = swap ? ps : pc;
  if (j & 4) sv = -sv;
  if ((j + 2) & 4) cv = -cv;
  s = std::signbit(x) ? -sv : sv;  // sin is odd, -0 included
  c = cv;
}

}  // namespace finger_lq::detail
