#pragma once
//! An extra state-dependent running cost for the iLQR, beside the quadratic cost of eq. 9.
//!
//! The solver adds dt * value(x_k, k) to the running cost of step k (k = 0..N-1) and uses
//! dt * (gradient, positive semi-definite Hessian approximation) from `accumulate` in its
//! backward pass, its adjoint gradient and its expected reduction. Implementations must not
//! allocate in `value` or `accumulate` (they run inside solver iterations).
#include "finger_lq/fwd.hpp"

namespace finger_lq {

template <int NX>
class RunningPenalty {
 public:
  virtual ~RunningPenalty() = default;
  //! The penalty at state x, step k, per second (the solver multiplies by dt).
  virtual Scalar value(const Vec<NX>& x, int k) const = 0;
  //! Adds scale * d value/dx to g and scale * a PSD Hessian (approximation) to H.
  virtual void accumulate(const Vec<NX>& x, int k, Scalar scale, Vec<NX>& g, Mat<NX, NX>& H) const = 0;
};

//! The sum of two running penalties (the solver takes one), e.g. the surface clearance and the
//! landing speed. Holds pointers: both must outlive it.
template <int NX>
class PenaltySum final : public RunningPenalty<NX> {
 public:
  PenaltySum(const RunningPenalty<NX>* a, const RunningPenalty<NX>* b) : a_(a), b_(b) {}
  Scalar value(const Vec<NX>& x, int k) const override { return a_->value(x, k) + b_->value(x, k); }
  void accumulate(const Vec<NX>& x, int k, Scalar scale, Vec<NX>& g, Mat<NX, NX>& H) const override {
    a_->accumulate(x, k, scale, g, H);
    b_->accumulate(x, k, scale, g, H);
  }

 private:
  const RunningPenalty<NX>* a_;
  const RunningPenalty<NX>* b_;
};

}  // namespace finger_lq
