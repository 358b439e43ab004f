#pragma once
//! The n-link planar chain: kinematics (p = H(theta), eq. 2) and rigid-body dynamics
//! M(theta), C(theta, thetadot), G(theta) of eq. 1, with analytic derivatives.
//!
//! Method. With absolute link angles phi = L theta (L lower-triangular ones) the kinetic
//! energy is T = 1/2 sum_jk h_jk cos(phi_j - phi_k) phidot_j phidot_k (+ inertias on the
//! diagonal), where h_jk = sum_{i >= max(j,k)} m_i a_ij a_ik and a_ij is the lever of link j
//! in the centre of mass of link i (l_j for j < i, the offset d_i for j = i). The joint-space
//! quantities are M = L^T Mabs L, C = L^T Cabs, G = L^T Gabs, where multiplying by L^T is a
//! reverse cumulative sum. For point masses at the distal ends and n = 3 these are eqs. 40-51
//! (with the M11 correction of docs/reference_problem.md).
#include <memory>
#include <string>
#include <type_traits>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain_params.hpp"
#include "finger_lq/model/sin_cos.hpp"

namespace finger_lq {

namespace detail {
//! The length of a vector or the order of a square matrix, as a compile-time constant when the
//! type has one: the loops below are then fully unrolled (for n = 3 a loop with a run-time bound
//! cost more than its dozen additions; it showed as 12 % of an iLQR solve in a profile).
template <class T>
Eigen::Index static_size(const T& x) {
  constexpr int R = T::RowsAtCompileTime;
  return R == Eigen::Dynamic ? x.rows() : R;
}
//! y = L x: cumulative sum (absolute from relative angles). In place is allowed.
template <class In, class Out>
void cumulative_sum(const In& x, Out& y) {
  Scalar acc = 0;
  const Eigen::Index n = static_size(x);
  for (Eigen::Index i = 0; i < n; ++i) {
    acc += x[i];
    y[i] = acc;
  }
}
//! y = L^T x: reverse cumulative sum (joint torques from absolute-angle forces).
template <class In, class Out>
void reverse_cumulative_sum(const In& x, Out& y) {
  Scalar acc = 0;
  for (Eigen::Index i = static_size(x) - 1; i >= 0; --i) {
    acc += x[i];
    y[i] = acc;
  }
}
//! Y = L^T X L for a square X: two-dimensional reverse cumulative sum, in place.
//! Whole rows, then whole columns: each element sees the same additions in the same order as
//! element-wise running sums, but as n - 1 vector additions per pass (column-major columns are
//! contiguous), not n^2 scalar ones through memory.
//! For a fixed size the two passes are fused column by column, right to left, in registers: each
//! column's suffix sum (the row pass) plus the finished column to its right (the column pass),
//! stored once. In place, the row pass's scalar stores were read back by the column pass's 16-byte
//! loads, a failed store-to-load forwarding that took 80 % of this function and 16 % of an n = 3
//! iLQR solve (perf, generic -O3 build). Every element sees the same additions in the same order,
//! so the result is bit for bit the two-pass one.
template <class MatT>
void congruence_with_cumsum(MatT& X) {
  constexpr int R = MatT::RowsAtCompileTime;
  if constexpr (R == Eigen::Dynamic) {
    const Eigen::Index n = X.rows();
    for (Eigen::Index i = n - 2; i >= 0; --i) X.row(i) += X.row(i + 1);
    for (Eigen::Index j = n - 2; j >= 0; --j) X.col(j) += X.col(j + 1);
  } else {
    Scalar right[R];  // the finished column j + 1
    for (int j = R - 1; j >= 0; --j) {
      Scalar down = 0;  // the row pass: suffix sum of column j from the bottom
      for (int i = R - 1; i >= 0; --i) {
        down = (i == R - 1) ? X(i, j) : X(i, j) + down;
        right[i] = (j == R - 1) ? down : down + right[i];
      }
      for (int i = 0; i < R; ++i) X(i, j) = right[i];
    }
  }
}
}  // namespace detail

//! A planar serial chain of N revolute joints (N = Dynamic: chosen at run time).
//! Constant after construction; every method is const, allocation-free for fixed N.
template <int N>
class Chain {
 public:
  static constexpr int Joints = N;
  static constexpr int States = state_dim(N);
  //! The results' types: Vec<N>, Mat<N, N>, ... for a fixed N; for N = Dynamic, the same run-time sizes
  //! bounded by kMaxDynamicJoints (fwd.hpp), on the stack, so that no evaluation allocates.
  using VecN = JointVec<N>;
  using MatN = BoundedMat<N, N, max_joints(N), max_joints(N)>;
  using Mat2N = BoundedMat<2, N, 2, max_joints(N)>;
  using Positions = BoundedMat<2, plus_one(N), 2, plus_one(max_joints(N))>;
  //! How vector arguments are taken: const Vec<N>& (fixed N), an Eigen::Ref (Dynamic: any VecX,
  //! bounded vector or segment binds without a copy).
  using ArgN = VecIn<N>;

  //! Validates `params` (InvalidArgument names the field) and its size against N.
  explicit Chain(const ChainParams& params);

  int dof() const { return static_cast<int>(lengths_.size()); }
  const ChainParams& params() const { return params_; }

  //! cos and sin of the absolute link angles phi_i (each n): the only trigonometry the dynamics
  //! need, since cos(phi_j - phi_k) and sin(phi_j - phi_k) follow from them. The overloads taking
  //! a LinkTrig share one evaluation between M, C, G and their derivatives (the solvers' hot path).
  struct LinkTrig {
    VecN c, s;
  };
  LinkTrig link_trig(const ArgN& theta) const;
  //! The same by the inline sin_cos (sin_cos.hpp: within 2 ulp of libm, ~1.5x faster): the free dynamics, which
  //! the solvers and the simulator evaluate at every node and substep. link_trig keeps libm's values for the contact
  //! functions, whose design's dense-QP test sits at the edge of its conditioning (test_constrained_lq: one ulp in
  //! the trigonometry (sin_cos there too) moved the paper design's controls by 4e-5 relative, against its 1e-5).
  LinkTrig fast_link_trig(const ArgN& theta) const;

  // ---------------------------------------------------------------- kinematics

  //! Absolute link angles phi_i = theta_1 + ... + theta_i [rad] (n).
  VecN absolute_angles(const ArgN& theta) const;

  //! Base, every joint and the fingertip in the plane [m] (2 x n+1); column 0 is the base (0, 0).
  Positions joint_positions(const ArgN& theta) const;

  //! Fingertip position p = H(theta) [m] (2).
  Vec2 fingertip(const ArgN& theta) const { return fingertip(link_trig(theta)); }
  Vec2 fingertip(const LinkTrig& t) const {
    Vec2 p = Vec2::Zero();
    for (int i = 0; i < dof(); ++i) p += lengths_[i] * Vec2(t.c[i], t.s[i]);
    return p;
  }

  //! J(theta) = dH/dtheta (eq. 2) [m/rad] (2 x n).
  Mat2N jacobian(const ArgN& theta) const { return jacobian(link_trig(theta)); }
  Mat2N jacobian(const LinkTrig& t) const;

  //! Jdot(theta, thetadot) thetadot: the velocity-product part of the fingertip acceleration [m/s^2] (2).
  Vec2 jacobian_dot_times_velocity(const ArgN& theta, const ArgN& thetadot) const {
    return jacobian_dot_times_velocity(link_trig(theta), thetadot);
  }
  Vec2 jacobian_dot_times_velocity(const LinkTrig& t, const ArgN& thetadot) const;

  // ---------------------------------------------------------------- dynamics (eq. 1)

  //! Inertia matrix M(theta) [kg m^2] (n x n), symmetric positive definite (eqs. 40-45 for the paper).
  MatN mass_matrix(const ArgN& theta) const { return mass_matrix(link_trig(theta)); }
  MatN mass_matrix(const LinkTrig& t) const;

  //! Centripetal and Coriolis torques C(theta, thetadot) [N m] (n) (eqs. 46-48 for the paper).
  VecN coriolis(const ArgN& theta, const ArgN& thetadot) const { return coriolis(link_trig(theta), thetadot); }
  VecN coriolis(const LinkTrig& t, const ArgN& thetadot) const;

  //! Gravity torques G(theta) [N m] (n); zero for the paper's horizontal plane.
  VecN gravity(const ArgN& theta) const;
  VecN gravity(const LinkTrig& t) const;

  //! C(theta, thetadot) + G(theta) [N m] (n).
  VecN nonlinear_effects(const ArgN& theta, const ArgN& thetadot) const {
    return nonlinear_effects(link_trig(theta), thetadot);
  }
  VecN nonlinear_effects(const LinkTrig& t, const ArgN& thetadot) const { return coriolis(t, thetadot) + gravity(t); }

  //! J(theta)^T f: joint torques balancing a force f [N] applied by the fingertip (n).
  VecN tip_force_torque(const ArgN& theta, const Vec2& f) const { return jacobian(theta).transpose() * f; }
  VecN tip_force_torque(const LinkTrig& t, const Vec2& f) const { return jacobian(t).transpose() * f; }

  //! Inverse dynamics tau = M thetaddot + C + G + J^T f [N m] (n), where f is the force the
  //! fingertip applies to the environment (eq. 4 with f of eq. 5).
  VecN inverse_dynamics(const ArgN& theta, const ArgN& thetadot, const ArgN& thetaddot,
                        const Vec2& tip_force = Vec2::Zero()) const {
    check(thetaddot, "thetaddot");
    return mass_matrix(theta) * thetaddot + nonlinear_effects(theta, thetadot) + tip_force_torque(theta, tip_force);
  }

  //! Partial derivatives of inverse_dynamics with respect to theta and thetadot (n x n each),
  //! holding thetaddot and the tip force fixed. Either output may be null (the first only as a typed
  //! null pointer: the outputs' matrix type MatT is deduced from it, any Eigen matrix the size fits,
  //! Mat<N, N> or, for the engine's own calls, the bounded MatN).
  template <class MatT>
  void inverse_dynamics_derivatives(const ArgN& theta, const ArgN& thetadot, const ArgN& thetaddot,
                                    const Vec2& tip_force, MatT* dtau_dtheta, no_deduce<MatT>* dtau_dthetadot) const {
    inverse_dynamics_derivatives(link_trig(theta), thetadot, thetaddot, tip_force, dtau_dtheta, dtau_dthetadot);
  }
  template <class MatT>
  void inverse_dynamics_derivatives(const LinkTrig& t, const ArgN& thetadot, const ArgN& thetaddot,
                                    const Vec2& tip_force, MatT* dtau_dtheta, no_deduce<MatT>* dtau_dthetadot) const;

  //! D = d(M(theta) v)/dtheta (n x n) for a fixed v: how the inertia matrix times a vector turns
  //! with the posture. With v = M^-1 c it gives the cross terms of the forward dynamics' second
  //! derivatives (free_dynamics_second_order).
  template <class MatT>
  void mass_matrix_product_derivative(const ArgN& theta, const ArgN& v, MatT& D) const {
    mass_matrix_product_derivative(link_trig(theta), v, D);
  }
  template <class MatT>
  void mass_matrix_product_derivative(const LinkTrig& t, const ArgN& v, MatT& D) const;

  //! Second derivatives of the scalar mu^T tau(theta, thetadot) of inverse_dynamics, holding
  //! thetaddot, the tip force and mu fixed: H_qq = d2/dtheta2, H_qv = d2/dtheta dthetadot (rows
  //! theta), H_vv = d2/dthetadot2 (n x n each).
  //!
  //! Method. In absolute angles phi = L theta and rates omega = L thetadot, mu^T tau is
  //! sum_jk h_jk mt_j (cos(phi_j - phi_k) at_k + sin(phi_j - phi_k) omega_k^2) plus one-angle gravity
  //! and tip-force terms, with mt = L mu and at = L thetaddot. A sum of functions of angle differences
  //! has zero row sums in its phi-Hessian, so only the off-diagonal entries are formed; the
  //! joint-space Hessians are L^T H L (a two-dimensional reverse cumulative sum).
  template <class MatT>
  void inverse_dynamics_hessian(const ArgN& theta, const ArgN& thetadot, const ArgN& thetaddot, const Vec2& tip_force,
                                const ArgN& mu, MatT& H_qq, MatT& H_qv, MatT& H_vv) const {
    inverse_dynamics_hessian(link_trig(theta), thetadot, thetaddot, tip_force, mu, H_qq, H_qv, H_vv);
  }
  template <class MatT>
  void inverse_dynamics_hessian(const LinkTrig& t, const ArgN& thetadot, const ArgN& thetaddot, const Vec2& tip_force,
                                const ArgN& mu, MatT& H_qq, MatT& H_qv, MatT& H_vv) const;

  //! Kinetic energy 1/2 thetadot^T M thetadot [J].
  Scalar kinetic_energy(const ArgN& theta, const ArgN& thetadot) const {
    return Scalar(0.5) * thetadot.dot(mass_matrix(theta) * thetadot);
  }

  //! Gravitational potential energy -sum_i m_i g . c_i [J] (zero without gravity).
  Scalar potential_energy(const ArgN& theta) const;

  //! For a run-time-sized chain of n = 3 links, the same chain with its size fixed (Chain<3>, built from the same
  //! parameters at construction); else null. The free functions of dynamics.hpp dispatch a Chain<Dynamic> of three
  //! links to the fixed-size engine through it, at run time (as BoundedSpdSolver does for M^-1): the paper's finger
  //! run-time-sized (Python's engine="dynamic") then computes its dynamics by the fixed-size code, bit for bit
  //! (issue 17, item 1). Always null for a fixed N.
  const Chain<3>* fixed_size_twin() const {
    if constexpr (N == Dynamic)
      return twin_.get();
    else
      return nullptr;
  }

 private:
  //! link_trig and fast_link_trig: the cumulative link angles, their sine and cosine by `sin_cos(phi, s, c)`.
  template <class SinCos>
  LinkTrig link_trig_by(const ArgN& theta, SinCos sin_cos) const;

  template <class V>
  void check(const V& v, const char* field) const {
    if (N == Dynamic) detail::require_size(v.size(), dof(), "Chain", field);
  }

  ChainParams params_;
  VecN lengths_;    // l_i [m] (n)
  MatN h_;          // mass-weighted lever products h_jk [kg m^2] (n x n), inertias on the diagonal
  VecN lever_sum_;  // sum_{i >= j} m_i a_ij [kg m] (n), for gravity
  // fixed_size_twin(): for N = Dynamic a shared immutable Chain<3> when n = 3 (copies of the chain share it; no
  // per-evaluation cost), for a fixed N an empty member.
  struct NoTwin {};
  std::conditional_t<N == Dynamic, std::shared_ptr<const Chain<3>>, NoTwin> twin_{};
};

// Chain: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int N>
Chain<N>::Chain(const ChainParams& params) : params_(params) {
  params_.validate();
  if (N != Dynamic) detail::require_size(params_.dof(), N, "Chain", "params.lengths");
  if (N == Dynamic && params_.dof() > kMaxDynamicJoints)  // before any bounded member is sized
    throw InvalidArgument("Chain: params.lengths must have at most kMaxDynamicJoints = " +
                              std::to_string(kMaxDynamicJoints) + " links for a run-time-sized chain, got " +
                              std::to_string(params_.dof()),
                          "params.lengths");
  const int n = params_.dof();
  lengths_ = params_.lengths;
  h_.setZero(n, n);
  lever_sum_.setZero(n);
  // a_ij: lever of link j in the centre of mass of link i (j <= i).
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      const Scalar aij = (j < i) ? params_.lengths[j] : params_.com_offsets[i];
      lever_sum_[j] += params_.masses[i] * aij;
      for (int k = 0; k <= i; ++k) {
        const Scalar aik = (k < i) ? params_.lengths[k] : params_.com_offsets[i];
        h_(j, k) += params_.masses[i] * aij * aik;
      }
    }
    h_(i, i) += params_.inertias[i];
  }
  if constexpr (N == Dynamic)
    if (n == 3) twin_ = std::make_shared<const Chain<3>>(params_);
}

template <int N>
template <class SinCos>
auto Chain<N>::link_trig_by(const ArgN& theta, SinCos sin_cos) const -> LinkTrig {
  check(theta, "theta");
  LinkTrig t{VecN(dof()), VecN(dof())};
  Scalar phi = 0;
  for (int i = 0; i < dof(); ++i) {
    phi += theta[i];
    sin_cos(phi, t.s[i], t.c[i]);
  }
  return t;
}

template <int N>
auto Chain<N>::link_trig(const ArgN& theta) const -> LinkTrig {
  return link_trig_by(theta, [](Scalar phi, Scalar& s, Scalar& c) {
    c = std::cos(phi);
    s = std::sin(phi);
  });
}

template <int N>
auto Chain<N>::fast_link_trig(const ArgN& theta) const -> LinkTrig {
  return link_trig_by(theta, [](Scalar phi, Scalar& s, Scalar& c) { detail::sin_cos(phi, s, c); });
}

template <int N>
auto Chain<N>::absolute_angles(const ArgN& theta) const -> VecN {
  check(theta, "theta");
  VecN phi(dof());
  detail::cumulative_sum(theta, phi);
  return phi;
}

template <int N>
auto Chain<N>::joint_positions(const ArgN& theta) const -> Positions {
  const VecN phi = absolute_angles(theta);
  Positions P(2, dof() + 1);
  P.col(0).setZero();
  for (int i = 0; i < dof(); ++i) P.col(i + 1) = P.col(i) + lengths_[i] * Vec2(std::cos(phi[i]), std::sin(phi[i]));
  return P;
}

template <int N>
auto Chain<N>::jacobian(const LinkTrig& t) const -> Mat2N {
  Mat2N J(2, dof());
  Vec2 acc = Vec2::Zero();
  for (int i = dof() - 1; i >= 0; --i) {
    acc += lengths_[i] * Vec2(-t.s[i], t.c[i]);
    J.col(i) = acc;
  }
  return J;
}

template <int N>
auto Chain<N>::jacobian_dot_times_velocity(const LinkTrig& t, const ArgN& thetadot) const -> Vec2 {
  check(thetadot, "thetadot");
  Vec2 a = Vec2::Zero();
  Scalar w = 0;
  for (int i = 0; i < dof(); ++i) {
    w += thetadot[i];
    a -= lengths_[i] * w * w * Vec2(t.c[i], t.s[i]);
  }
  return a;
}

template <int N>
auto Chain<N>::mass_matrix(const LinkTrig& t) const -> MatN {
  const VecN &c = t.c, &s = t.s;
  MatN M(dof(), dof());
  for (int j = 0; j < dof(); ++j)
    for (int k = 0; k < dof(); ++k) M(j, k) = h_(j, k) * (c[j] * c[k] + s[j] * s[k]);  // cos(phi_j - phi_k)
  detail::congruence_with_cumsum(M);
  return M;
}

template <int N>
auto Chain<N>::coriolis(const LinkTrig& t, const ArgN& thetadot) const -> VecN {
  check(thetadot, "thetadot");
  const VecN &cs = t.c, &sn = t.s;
  VecN w(dof()), out(dof());
  detail::cumulative_sum(thetadot, w);
  for (int j = 0; j < dof(); ++j) {
    Scalar acc = 0;
    for (int k = 0; k < dof(); ++k)
      acc += h_(j, k) * (sn[j] * cs[k] - cs[j] * sn[k]) * w[k] * w[k];  // sin(phi_j - phi_k)
    out[j] = acc;
  }
  detail::reverse_cumulative_sum(out, out);
  return out;
}

template <int N>
auto Chain<N>::gravity(const ArgN& theta) const -> VecN {
  if (params_.gravity.isZero(0)) {  // the paper's horizontal plane: skip the trigonometry
    check(theta, "theta");
    return VecN::Zero(dof());
  }
  return gravity(link_trig(theta));
}

template <int N>
auto Chain<N>::gravity(const LinkTrig& t) const -> VecN {
  VecN g(dof());
  const Vec2& gv = params_.gravity;
  if (gv.isZero(0)) {
    g.setZero();
    return g;
  }
  const VecN &c = t.c, &s = t.s;
  for (int j = 0; j < dof(); ++j) g[j] = -lever_sum_[j] * (-s[j] * gv.x() + c[j] * gv.y());
  detail::reverse_cumulative_sum(g, g);
  return g;
}

template <int N>
template <class MatT>
auto Chain<N>::inverse_dynamics_derivatives(const LinkTrig& t, const ArgN& thetadot, const ArgN& thetaddot,
                                            const Vec2& tip_force, MatT* dtau_dtheta,
                                            no_deduce<MatT>* dtau_dthetadot) const -> void {
  check(thetadot, "thetadot");
  check(thetaddot, "thetaddot");
  const int n = dof();
  const VecN &c = t.c, &s = t.s;
  VecN w(n), a(n);
  detail::cumulative_sum(thetadot, w);
  detail::cumulative_sum(thetaddot, a);
  // One sweep over the pairs (j, m) for both outputs: they share sin(phi_j - phi_m).
  MatT* Dq = dtau_dtheta;
  MatT* Dv = dtau_dthetadot;
  if (Dq) Dq->resize(n, n);
  if (Dv) Dv->resize(n, n);
  for (int j = 0; j < n; ++j) {
    Scalar row = 0;
    for (int m = 0; m < n; ++m) {
      const Scalar sin_d = s[j] * c[m] - c[j] * s[m];
      if (Dq) {
        const Scalar cos_d = c[j] * c[m] + s[j] * s[m];
        const Scalar v = h_(j, m) * (sin_d * a[m] - cos_d * w[m] * w[m]);
        (*Dq)(j, m) = v;
        row += v;
      }
      if (Dv) (*Dv)(j, m) = 2 * h_(j, m) * sin_d * w[m];
    }
    if (Dq) {
      const Vec2 e(c[j], s[j]);
      (*Dq)(j, j) += -row + lever_sum_[j] * e.dot(params_.gravity) - lengths_[j] * e.dot(tip_force);
    }
  }
  if (Dq) detail::congruence_with_cumsum(*Dq);
  if (Dv) detail::congruence_with_cumsum(*Dv);
}

template <int N>
template <class MatT>
auto Chain<N>::mass_matrix_product_derivative(const LinkTrig& t, const ArgN& v, MatT& D) const -> void {
  check(v, "v");
  const int n = dof();
  const VecN &c = t.c, &s = t.s;
  VecN a(n);
  detail::cumulative_sum(v, a);
  D.resize(n, n);
  for (int j = 0; j < n; ++j) {
    Scalar row = 0;
    for (int m = 0; m < n; ++m) {
      D(j, m) = h_(j, m) * (s[j] * c[m] - c[j] * s[m]) * a[m];  // h_jm sin(phi_j - phi_m) (L v)_m
      row += D(j, m);
    }
    D(j, j) -= row;
  }
  detail::congruence_with_cumsum(D);
}

template <int N>
template <class MatT>
auto Chain<N>::inverse_dynamics_hessian(const LinkTrig& t, const ArgN& thetadot, const ArgN& thetaddot,
                                        const Vec2& tip_force, const ArgN& mu, MatT& H_qq, MatT& H_qv, MatT& H_vv) const
    -> void {
  check(thetadot, "thetadot");
  check(thetaddot, "thetaddot");
  check(mu, "mu");
  const int n = dof();
  const VecN &c = t.c, &s = t.s;
  VecN w(n), at(n), mt(n);
  detail::cumulative_sum(thetadot, w);
  detail::cumulative_sum(thetaddot, at);
  detail::cumulative_sum(mu, mt);
  H_qq.resize(n, n);
  H_qv.resize(n, n);
  H_vv.setZero(n, n);
  for (int a = 0; a < n; ++a) {
    Scalar row = 0, cos_sum = 0;
    for (int b = 0; b < n; ++b) {
      const Scalar sin_ab = s[a] * c[b] - c[a] * s[b], cos_ab = c[a] * c[b] + s[a] * s[b];
      // phi-phi, a != b: the cos-terms give (w_ab + w_ba) cos, the sin-terms (w_ab - w_ba) sin.
      const Scalar hab = (a == b) ? 0
                                  : (h_(a, b) * mt[a] * at[b] + h_(b, a) * mt[b] * at[a]) * cos_ab +
                                        (h_(a, b) * mt[a] * w[b] * w[b] - h_(b, a) * mt[b] * w[a] * w[a]) * sin_ab;
      H_qq(a, b) = hab;
      row += hab;
      // phi_a-omega_b: d/dphi_a of 2 omega_b sum_j h_jb mt_j sin(phi_j - phi_b).
      H_qv(a, b) = 2 * w[b] * h_(a, b) * mt[a] * cos_ab;
      cos_sum += h_(b, a) * mt[b] * cos_ab;                              // sum_j h_ja mt_j cos(phi_j - phi_a)
      H_vv(a, a) += 2 * h_(b, a) * mt[b] * (s[b] * c[a] - c[b] * s[a]);  // omega_a-omega_a
    }
    H_qv(a, a) -= 2 * w[a] * cos_sum;
    const Vec2 e_perp(-s[a], c[a]);
    H_qq(a, a) = -row + mt[a] * (lever_sum_[a] * e_perp.dot(params_.gravity) - lengths_[a] * e_perp.dot(tip_force));
  }
  detail::congruence_with_cumsum(H_qq);
  detail::congruence_with_cumsum(H_qv);
  detail::congruence_with_cumsum(H_vv);
}

template <int N>
auto Chain<N>::potential_energy(const ArgN& theta) const -> Scalar {
  const VecN phi = absolute_angles(theta);
  Scalar v = 0;
  for (int j = 0; j < dof(); ++j) v -= lever_sum_[j] * Vec2(std::cos(phi[j]), std::sin(phi[j])).dot(params_.gravity);
  return v;
}

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_CHAIN_INSTANTIATIONS(EXTERN, N) EXTERN template class Chain<N>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_CHAIN_INSTANTIATIONS(extern, 3)
FINGER_LQ_CHAIN_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
