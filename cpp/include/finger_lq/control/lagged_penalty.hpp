#pragma once
//! A running penalty of the chain's state x = (theta, thetadot) applied to the lagged state z = (x, tau) (issue 18):
//! the free-phase iLQR on LaggedChainModel keeps the paper task's surface clearance (SurfaceClearance reads only
//! theta), with value(z) = inner.value(x) and its gradient and Hessian in the x block, zero in the tau block.
#include "finger_lq/control/running_penalty.hpp"
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/actuator.hpp"

namespace finger_lq {

//! Wraps a RunningPenalty of the 2n chain state for the 3n lagged state. Holds a reference to `inner`, which must
//! outlive it. Allocation-free in value() and accumulate() (scratch sized at construction); not thread-safe.
template <int N>
class LaggedStatePenalty final : public RunningPenalty<lagged_state_dim(N)> {
 public:
  static constexpr int NX = lagged_state_dim(N);
  static constexpr int NC = state_dim(N);

  //! `n` joints (checked against N when N is fixed).
  LaggedStatePenalty(const RunningPenalty<NC>& inner, int n) : inner_(inner), n_(n) {
    detail::require(n >= 1 && (N == Dynamic || n == N),
                    "LaggedStatePenalty: n must be >= 1 and equal N, got " + std::to_string(n), "n");
    x_.setZero(2 * n);
    g_.setZero(2 * n);
    H_.setZero(2 * n, 2 * n);
  }

  Scalar value(const Vec<NX>& z, int k) const override {
    x_ = z.head(2 * n_);
    return inner_.value(x_, k);
  }

  void accumulate(const Vec<NX>& z, int k, Scalar scale, Vec<NX>& g, Mat<NX, NX>& H) const override {
    x_ = z.head(2 * n_);
    g_.setZero();
    H_.setZero();
    inner_.accumulate(x_, k, scale, g_, H_);
    g.head(2 * n_) += g_;
    H.topLeftCorner(2 * n_, 2 * n_) += H_;
  }

 private:
  const RunningPenalty<NC>& inner_;
  int n_;
  mutable Vec<NC> x_, g_;  // scratch: the chain state and the inner gradient (2n)
  mutable Mat<NC, NC> H_;  // scratch: the inner Hessian (2n x 2n)
};

}  // namespace finger_lq
