#pragma once
//! The chain with first-order actuator lag as a discrete model for the iLQR (issue 18): the state is
//! z = (theta, thetadot, tau) (3n), the control the command u (n), and explicit Euler of
//!   theta' = thetadot,   thetadot' = M^-1 (tau - C - G)  (eq. 6 with tau in place of u),   tau' = (u - tau) / T
//! gives z_{k+1} = z_k + dt Fz(z_k, u_k) with (docs/actuator_lag.md)
//!   A = I + dt [[F_x, F_u], [0, -I/T]] (3n x 3n),   B = dt [0; 0; I/T] (3n x n),
//! F_x, F_u the chain's free-dynamics Jacobians at (x, tau). The model meets the discrete_model.hpp contract.
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/actuator.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq {

//! The chain's free dynamics with a torque lag under explicit Euler. T > 0 and no delay (detail::require_lag).
template <int N>
class LaggedChainModel {
 public:
  static constexpr int NX = lagged_state_dim(N);
  static constexpr int NU = N;
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatSS = Mat<NX, NX>;
  using MatSU = Mat<NX, NU>;
  using MatUS = Mat<NU, NX>;

  //! Throws InvalidArgument naming time_constant (T = 0 or invalid) or delay_steps (> 0).
  LaggedChainModel(const Chain<N>& chain, const ActuatorParams& actuator) : chain_(chain), actuator_(actuator) {
    detail::require_lag(actuator, "LaggedChainModel");
  }

  int nx() const { return 3 * chain_.dof(); }
  int nu() const { return chain_.dof(); }
  const Chain<N>& chain() const { return chain_; }
  const ActuatorParams& actuator() const { return actuator_; }

  //! z_next = z + dt Fz(z, u); A (3n x 3n) and B (3n x n) as in the header note when non-null.
  void step(const VecS& z, const VecU& u, Scalar dt, VecS& z_next, MatSS* A = nullptr, MatSU* B = nullptr) const;

  //! Hzz = sum_i p_i d2f_i/dz2 (3n x 3n, symmetric), Huz = sum_i p_i d2f_i/dudz (n x 3n), analytic.
  //! p^T f = p^T z + dt p_q^T thetadot + dt p_v^T thetaddot(x, tau) + dt/T p_tau^T (u - tau): only thetaddot is
  //! nonlinear, and it is the chain's free acceleration with tau as its input, so its second derivatives are
  //! free_dynamics_second_order's (Hxx, and Htaux in the place of Hux) contracted with dt p_v; thetaddot is affine
  //! in tau (d2/dtau2 = 0) and the command enters only the linear lag row, so Huz = 0 and d2f/du2 = 0.
  void second_order(const VecS& z, const VecU& u, Scalar dt, const VecS& p, MatSS& Hzz, MatUS& Huz) const;

 private:
  Chain<N> chain_;
  ActuatorParams actuator_;
};

// LaggedChainModel: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int N>
auto LaggedChainModel<N>::step(const VecS& z, const VecU& u, Scalar dt, VecS& z_next, MatSS* A, MatSU* B) const
    -> void {
  const int n = chain_.dof();
  const Vec<state_dim(N)> x = z.head(2 * n);
  const Vec<N> tau = z.tail(n);
  Mat<state_dim(N), state_dim(N)> Fx;
  Mat<state_dim(N), N> Fu;
  const Vec<state_dim(N)> xdot = free_dynamics(chain_, x, tau, A ? &Fx : nullptr, A ? &Fu : nullptr);
  const Scalar a = dt / actuator_.time_constant;  // the lag's Euler gain dt / T
  z_next.resize(3 * n);
  z_next.head(2 * n) = x + dt * xdot;
  z_next.tail(n) = tau + a * (u - tau);
  if (A) {
    A->setZero(3 * n, 3 * n);
    A->topLeftCorner(2 * n, 2 * n) = dt * Fx;
    A->topLeftCorner(2 * n, 2 * n).diagonal().array() += 1;
    A->topRightCorner(2 * n, n) = dt * Fu;
    A->bottomRightCorner(n, n).diagonal().setConstant(1 - a);
  }
  if (B) {
    B->setZero(3 * n, n);
    B->bottomRows(n).diagonal().setConstant(a);
  }
}

template <int N>
auto LaggedChainModel<N>::second_order(const VecS& z, const VecU& /*u*/, Scalar dt, const VecS& p, MatSS& Hzz,
                                       MatUS& Huz) const -> void {
  const int n = chain_.dof();
  const Vec<state_dim(N)> x = z.head(2 * n);
  const Vec<N> tau = z.tail(n);
  const Vec<N> c = dt * p.segment(n, n);  // dt p_v: the weight of thetaddot in p^T f
  Mat<state_dim(N), state_dim(N)> Hxx;
  Mat<N, state_dim(N)> Htx;  // d2(c^T thetaddot)/dtau dx (n x 2n)
  free_dynamics_second_order(chain_, x, tau, c, Hxx, Htx);
  Hzz.setZero(3 * n, 3 * n);
  Hzz.topLeftCorner(2 * n, 2 * n) = Hxx;
  Hzz.bottomLeftCorner(n, 2 * n) = Htx;
  Hzz.topRightCorner(2 * n, n) = Htx.transpose();
  Huz.setZero(n, 3 * n);
}

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_LAGGED_MODEL_INSTANTIATIONS(EXTERN, N) EXTERN template class LaggedChainModel<N>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_LAGGED_MODEL_INSTANTIATIONS(extern, 3)
FINGER_LQ_LAGGED_MODEL_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
