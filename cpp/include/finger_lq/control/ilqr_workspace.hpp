#pragma once
//! The iLQR's scratch: every buffer one solve writes besides its result (as Proxsuite's Workspace
//! beside its Settings / Model / Results).
//!
//! The allocation-free promise lives here: resize() is the only place the workspace allocates, and
//! IlqrSolver calls it once, at construction (with the result's own arrays and the trace's reserve).
//! An iteration only writes into these buffers, so a re-solve of the same sizes allocates nothing
//! when the sizes are fixed at compile time (test_no_malloc_ilqr). With Dynamic sizes, Eigen's
//! temporaries in the passes' products may still allocate.
#include <vector>

#include "finger_lq/control/box_qp.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/spd_factor.hpp"

namespace finger_lq {

//! Scratch of an iLQR solve with states of size NX and controls of size NU (fixed or Dynamic).
//! Names follow the passes: V the value function (the paper's S_k, v_k), Q the Q-function
//! (Tassa 2012), p the costate, A/B the dynamics' Jacobians (eq. 8).
template <int NX, int NU>
struct IlqrWorkspace {
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatSS = Mat<NX, NX>;
  using MatSU = Mat<NX, NU>;
  using MatUS = Mat<NU, NX>;
  using MatUU = Mat<NU, NU>;

  //! Sizes every buffer for nx states, nu controls and `horizon` N steps, zeroed; the one allocation.
  void resize(int nx, int nu, int horizon);

  // Trajectories over the horizon.
  std::vector<VecS> x_new;           //!< candidate states (N+1)
  std::vector<VecU> u_new;           //!< candidate controls (N)
  std::vector<VecS> dx;              //!< linearised deviations of paper mode (N+1)
  std::vector<MatSS> A;              //!< df/dx (N, nx x nx): the nominal's, or the last candidate's
  std::vector<MatSU> B;              //!< df/du (N, nx x nu): likewise
  bool derivatives_current = false;  //!< A, B belong to the nominal (else to the last candidate)
  bool candidate_derivatives = false;  //!< the last rollout_feedback wrote A, B of its candidate

  // Per-solve weights of eq. 9.
  MatSS dtQ;  //!< dt Q, the per-step state weight (nx x nx)
  MatUU dtR;  //!< dt R, the per-step control weight (nu x nu)

  // Backward pass, per node: value function, Q-function, second-order terms.
  VecS Vx, Qx;              //!< v_{k+1} / V_x and Q_x (nx)
  MatSS Vxx, Qxx;           //!< S_{k+1} / V_xx and Q_xx (nx x nx)
  MatSS Hxx;                //!< ddp: V_x . f_xx (nx x nx)
  MatUS Hux;                //!< ddp: V_x . f_ux (nu x nx)
  MatSS SA;                 //!< S_{k+1} A (nx x nx)
  MatSS Acl;                //!< A - B K of the Joseph-form value update, then K^T H_ux (ddp)
  MatUS RK;                 //!< dt R K of the Joseph-form value update
  MatSU SB;                 //!< S_{k+1} B, then reused for K^T Q_uu (nx x nu)
  MatUS Qux;                //!< B^T S_{k+1} A of the paper's pass (nu x nx)
  MatSU Qxu;                //!< Q_ux^T of the regularised pass (nx x nu)
  MatUU Quu, Quu_reg;       //!< Q_uu and Q_uu + mu s I (nu x nu)
  VecU Qu, du;              //!< Q_u; u_k - u_ref, or the paper's step du_k (nu)
  VecU box_lo, box_hi;      //!< the box QP's bounds on the step (nu)
  BoxQp<NU> box;            //!< control-limited backward pass
  SpdFactor<NU> chol;       //!< factor of Q_uu (+ mu s I): K and k by substitution
  Scalar dV1 = 0, dV2 = 0;  //!< expected reduction of a step alpha: -(alpha dV1 + alpha^2 dV2)
  Scalar expected = 0;      //!< paper mode: the reduction eq. 9's quadratic model predicts for du

  // Penalty derivatives at a node.
  VecS pg;   //!< dt * penalty gradient (nx)
  MatSS pH;  //!< dt * penalty Hessian (nx x nx)

  // Costate (adjoint) pass and the gradient it gives.
  VecS p, gs;                                       //!< costate p_{k+1} and A^T p (nx)
  VecU gu, gr;                                      //!< B^T p and dt R (u_k - u_ref) (nu)
  Scalar gmax = 0, gscale = 0;                      //!< running max of |dJ/du_k| and of its scale
  Scalar gradient_norm = 0, relative_gradient = 0;  //!< of the last completed pass

  // General scratch.
  VecS tmp_s;  //!< (nx)
  VecU tmp_u;  //!< (nu)
};

template <int NX, int NU>
void IlqrWorkspace<NX, NU>::resize(int nx, int nu, int horizon) {
  const VecS zs = VecS::Zero(nx);
  const VecU zu = VecU::Zero(nu);
  x_new.assign(horizon + 1, zs);
  u_new.assign(horizon, zu);
  dx.assign(horizon + 1, zs);
  A.assign(horizon, MatSS::Zero(nx, nx));
  B.assign(horizon, MatSU::Zero(nx, nu));
  derivatives_current = false;
  dtQ = MatSS::Zero(nx, nx);
  dtR = MatUU::Zero(nu, nu);
  Vx = zs;
  Qx = zs;
  Vxx = MatSS::Zero(nx, nx);
  Qxx = MatSS::Zero(nx, nx);
  Hxx = MatSS::Zero(nx, nx);
  Hux = MatUS::Zero(nu, nx);
  SA = MatSS::Zero(nx, nx);
  Acl = MatSS::Zero(nx, nx);
  RK = MatUS::Zero(nu, nx);
  SB = MatSU::Zero(nx, nu);
  Qux = MatUS::Zero(nu, nx);
  Qxu = MatSU::Zero(nx, nu);
  Quu = MatUU::Zero(nu, nu);
  Quu_reg = MatUU::Zero(nu, nu);
  Qu = zu;
  du = zu;
  box_lo = zu;
  box_hi = zu;
  box.resize(nu);
  chol.compute(MatUU::Identity(nu, nu));  // sizes the factor (Dynamic: the one allocation)
  pg = zs;
  pH = MatSS::Zero(nx, nx);
  p = zs;
  gs = zs;
  gu = zu;
  gr = zu;
  tmp_s = zs;
  tmp_u = zu;
}

}  // namespace finger_lq
