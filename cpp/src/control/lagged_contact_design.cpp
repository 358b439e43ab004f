// The lagged contact design's non-template parts (control/lagged_contact_design.hpp), compiled once rather than in
// every file that includes the header.
#include "finger_lq/control/lagged_contact_design.hpp"

namespace finger_lq::detail {

ConstrainedLqSettings lagged_settings(const ConstrainedLqSettings& s, const VecX& tau0, Scalar torque_weight) {
  const Eigen::Index n = tau0.size();
  ConstrainedLqSettings z = s;
  auto pad = [n](const MatX& X, Scalar w) {
    MatX Z = MatX::Zero(X.rows() + n, X.cols() + n);
    Z.topLeftCorner(X.rows(), X.cols()) = X;
    Z.bottomRightCorner(n, n).diagonal().setConstant(w);
    return Z;
  };
  z.Q = pad(s.Q, 0);
  z.Qf = pad(s.Qf, torque_weight);
  if (s.x_star.size()) {
    z.x_star.resize(s.x_star.size() + n);
    z.x_star << s.x_star, tau0;  // the torque's terminal target: rest (weighted only by torque_weight)
  }
  if (s.x_ref.size()) {
    z.x_ref.resize(s.x_ref.size() + n);
    z.x_ref << s.x_ref, VecX::Zero(n);
  }
  if (s.u_ref_at_equilibrium) {  // as design_constrained_lq: weight the command's deviation from u0 = tau0
    z.u_ref = tau0;
    z.u_ref_at_equilibrium = false;
  }
  return z;
}

RiccatiSequence solve_riccati_last_force(const MatX& Abar, const MatX& Bbar, const ReducedCost& c, const MatX& Dbar,
                                         const MatX& P_last, const VecX& dlambda, int N) {
  ReducedCost last = c;
  const MatX DtP = Dbar.transpose() * P_last;
  const MatX Qadd = 0.5 * (DtP * Dbar + (DtP * Dbar).transpose());
  last.Qbar += Qadd;
  last.calQ += Qadd;  // Pbar = Dbar^T P Ebar = 0 (Ebar = 0): calQ = Qbar
  last.xbar0 += DtP * dlambda;
  last.stage_constant += 0.5 * dlambda.dot(P_last * dlambda);
  const RiccatiSequence tail = solve_riccati(Abar, Bbar, last, 1);
  if (N == 1) return tail;
  ReducedCost head = c;
  head.Qbar_f = tail.S[0];
  head.v_N = tail.v[0];
  head.terminal_constant = tail.c[0];
  RiccatiSequence r = solve_riccati(Abar, Bbar, head, N - 1);
  r.S.back() = tail.S[0];  // S_{N-1}, v_{N-1}, c_{N-1}: the tail's (the same values), then S_N, v_N, c_N
  r.S.push_back(tail.S[1]);
  r.v.push_back(tail.v[1]);
  r.c.push_back(tail.c[1]);
  r.K.push_back(tail.K[0]);
  r.Kv.push_back(tail.Kv[0]);
  r.Ku.push_back(tail.Ku[0]);
  r.Kx.push_back(tail.Kx[0]);
  r.feedforward.push_back(tail.feedforward[0]);
  return r;
}

}  // namespace finger_lq::detail
