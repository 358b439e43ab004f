#pragma once
//! The box-constrained QP of control-limited DDP (Tassa, Mansard, Todorov, ICRA 2014).
#include <Eigen/Cholesky>
#include <cmath>

#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! A size-n LLT workspace with every member set: Eigen 3.4's LLT(Index) leaves its status
//! (m_info) uninitialised, and moving such an object reads it (UBSan: "load of value ..., which is
//! not a valid value for type 'ComputationInfo'", found by the sanitizer CI). Factorising the
//! identity sets it. Setup only: the Dynamic case allocates here, never in an iteration.
template <class MatUU>
Eigen::LLT<MatUU> initialised_llt(Eigen::Index n) {
  return Eigen::LLT<MatUU>(MatUU::Identity(n, n));
}

//! Box-constrained QP  min 1/2 d^T H d + g^T d  subject to lo <= d <= hi  (H symmetric), by
//! projected Newton with an Armijo search along the projection arc, as Tassa's boxQP
//! (Tassa, Mansard, Todorov, ICRA 2014). Workspace sized once; allocation-free for fixed NU.
template <int NU>
struct BoxQp {
  using VecU = Vec<NU>;
  using MatUU = Mat<NU, NU>;
  Eigen::Array<bool, NU, 1> free;  //!< on return: entries not held at a bound (nu)
  Eigen::LLT<MatUU> llt;           //!< on return: factor of H on the free set, identity elsewhere
  MatUU Hfree;                     // (nu x nu)
  VecU grad, dir, cand, Hz;        // (nu)
  int iterations = 0;              //!< Newton iterations of the last solve

  void resize(Eigen::Index nu) {
    free = Eigen::Array<bool, NU, 1>::Constant(nu, true);
    llt = initialised_llt<MatUU>(nu);
    Hfree = MatUU::Zero(nu, nu);
    grad = dir = cand = Hz = VecU::Zero(nu);
  }

  //! Solves from the start d (in/out, projected into the box first). Returns false if H is not
  //! positive definite on the free set.
  bool solve(const MatUU& H, const VecU& g, const VecU& lo, const VecU& hi, VecU& d) {
    const Eigen::Index n = d.size();
    d = d.cwiseMax(lo).cwiseMin(hi);
    Scalar val = value(H, g, d);
    for (iterations = 0; iterations < 100; ++iterations) {
      update_free_set(H, g, lo, hi, d);
      factor(H);
      if (llt.info() != Eigen::Success) return false;
      if (!free.any()) break;
      for (Eigen::Index i = 0; i < n; ++i)
        if (!free[i]) grad[i] = 0;
      dir = grad;  // in place: for Dynamic sizes llt.solve's result would be a heap temporary
      llt.solveInPlace(dir);
      dir = -dir;  // Newton step on the free set, zero on the clamped set
      const Scalar sdotg = dir.dot(grad);
      if (!(sdotg < 0)) break;  // stationary on this face
      Scalar step = 1, vnew = val;
      bool ok = false;
      for (int ls = 0; ls < 60; ++ls, step *= Scalar(0.6)) {
        cand = (d + step * dir).cwiseMax(lo).cwiseMin(hi);
        vnew = value(H, g, cand);
        if (vnew - val <= Scalar(0.1) * grad.dot(cand - d)) {
          ok = true;
          break;
        }
      }
      if (!ok) break;
      const Scalar improvement = val - vnew;
      d = cand;
      val = vnew;
      if (improvement <= Scalar(1e-14) * std::abs(val)) break;
    }
    update_free_set(H, g, lo, hi, d);
    factor(H);
    return llt.info() == Eigen::Success;
  }

 private:
  Scalar value(const MatUU& H, const VecU& g, const VecU& z) {
    Hz.noalias() = H * z;  // the product evaluated here, not as a (Dynamic: heap) temporary
    return z.dot(Scalar(0.5) * Hz + g);
  }
  void update_free_set(const MatUU& H, const VecU& g, const VecU& lo, const VecU& hi, const VecU& d) {
    grad.noalias() = H * d;
    grad += g;
    for (Eigen::Index i = 0; i < d.size(); ++i)
      free[i] = !((d[i] <= lo[i] && grad[i] > 0) || (d[i] >= hi[i] && grad[i] < 0));
  }
  void factor(const MatUU& H) {
    Hfree = H;
    for (Eigen::Index i = 0; i < H.rows(); ++i)
      if (!free[i]) {
        Hfree.row(i).setZero();
        Hfree.col(i).setZero();
        Hfree(i, i) = 1;
      }
    llt.compute(Hfree);
  }
};

}  // namespace finger_lq
