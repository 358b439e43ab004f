#pragma once
//! The quadratic cost of the free phase (eqs. 7 and 9), discretised as docs/reference_problem.md prescribes.
//!
//! Discrete cost over N steps of length dt (the rectangle rule of eq. 7's integral):
//!
//!   J = 1/2 (x_N - x*)^T Qf (x_N - x*)
//!     + 1/2 sum_{k=0}^{N-1} dt [ (x_k - x_ref)^T Q (x_k - x_ref) + (u_k - u_ref)^T R (u_k - u_ref) ].
//!
//! Q and R are the continuous-time weights of eq. 7 (per second); eq. 9's per-step weights are
//! dt Q and dt R. Eq. 7 regulates x and u about zero (x_ref = 0, u_ref = 0, the defaults); the
//! references are there for later tasks (e.g. holding a contact torque). The paper's free phase
//! (eq. 53) is Q = 0, R = r I (r = 1e-4), Qf = I, x* = (theta0, 0): `QuadraticCost::paper_free`.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

namespace detail {
//! a^T W a for a square W and a vector (expression) a. For fixed sizes Eigen's a.dot(W * a), as the
//! fixed-size engine always computed it; for run-time sizes a loop over W's columns, sum_j a_j (W_j . a),
//! the same products in another order (a few ulps of |a|^2 |W| apart), because the product W * a inside
//! a dot is a heap temporary for Dynamic sizes (issue 17: the Dynamic engine's solves allocate nothing).
template <class MatW, class VecA>
Scalar quadratic_form(const MatW& W, const VecA& a) {
  if constexpr (MatW::RowsAtCompileTime != Eigen::Dynamic && VecA::RowsAtCompileTime != Eigen::Dynamic) {
    return a.dot(W * a);
  } else {
    Scalar s = 0;
    for (Eigen::Index j = 0; j < W.cols(); ++j) s += a.coeff(j) * W.col(j).dot(a);
    return s;
  }
}
}  // namespace detail

//! Quadratic running and terminal cost for a state of size NX and a control of size NU
//! (either may be Dynamic).
template <int NX, int NU>
struct QuadraticCost {
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatSS = Mat<NX, NX>;
  using MatUU = Mat<NU, NU>;

  MatSS Q;        //!< running state weight [per s] (nx x nx), symmetric positive semi-definite (eq. 7)
  MatUU R;        //!< running control weight [per s] (nu x nu), symmetric positive definite (eq. 7)
  MatSS Qf;       //!< terminal weight (nx x nx), symmetric positive semi-definite (eq. 7)
  VecS x_target;  //!< x*, the terminal target (nx)
  VecS x_ref;     //!< running state reference (nx); zero in eq. 7
  VecU u_ref;     //!< running control reference (nu); zero in eq. 7

  //! Q = 0, R = r I, Qf = qf I, target x*, zero references: eq. 53 with r = 1e-4, qf = 1.
  static QuadraticCost terminal_and_effort(const VecS& target, Scalar r, Scalar qf = 1) {
    const Eigen::Index nx = target.size(), nu = nx / 2;
    QuadraticCost c;
    c.Q = MatSS::Zero(nx, nx);
    c.R = r * MatUU::Identity(nu, nu);
    c.Qf = qf * MatSS::Identity(nx, nx);
    c.x_target = target;
    c.x_ref = VecS::Zero(nx);
    c.u_ref = VecU::Zero(nu);
    return c;
  }

  Eigen::Index nx() const { return Q.rows(); }
  Eigen::Index nu() const { return R.rows(); }

  //! Throws InvalidArgument naming the field: sizes against (nx, nu), finiteness, symmetry,
  //! Q and Qf positive semi-definite, R positive definite.
  void validate(Eigen::Index nx_expected, Eigen::Index nu_expected, const char* where = "QuadraticCost") const {
    check_square(Q, nx_expected, where, "cost.Q");
    check_square(Qf, nx_expected, where, "cost.Qf");
    check_square(R, nu_expected, where, "cost.R");
    detail::require_size(x_target.size(), nx_expected, where, "cost.x_target");
    detail::require_size(x_ref.size(), nx_expected, where, "cost.x_ref");
    detail::require_size(u_ref.size(), nu_expected, where, "cost.u_ref");
    detail::require_finite(x_target, where, "cost.x_target");
    detail::require_finite(x_ref, where, "cost.x_ref");
    detail::require_finite(u_ref, where, "cost.u_ref");
    check_definite(Q, false, where, "cost.Q");
    check_definite(Qf, false, where, "cost.Qf");
    check_definite(R, true, where, "cost.R");
  }

  //! One running term 1/2 dt [(x - x_ref)^T Q (x - x_ref) + (u - u_ref)^T R (u - u_ref)].
  Scalar running(const VecS& x, const VecU& u, Scalar dt) const {
    if constexpr (NX == Eigen::Dynamic || NU == Eigen::Dynamic) {  // no heap temporary (detail::quadratic_form)
      return Scalar(0.5) * dt * (detail::quadratic_form(Q, x - x_ref) + detail::quadratic_form(R, u - u_ref));
    } else {
      const VecS dx = x - x_ref;
      const VecU du = u - u_ref;
      return Scalar(0.5) * dt * (dx.dot(Q * dx) + du.dot(R * du));
    }
  }

  //! The terminal term 1/2 (x - x*)^T Qf (x - x*).
  Scalar terminal(const VecS& x) const {
    if constexpr (NX == Eigen::Dynamic) {
      return Scalar(0.5) * detail::quadratic_form(Qf, x - x_target);
    } else {
      const VecS dx = x - x_target;
      return Scalar(0.5) * dx.dot(Qf * dx);
    }
  }

 private:
  template <class M>
  static void check_square(const M& m, Eigen::Index n, const char* where, const char* field) {
    if (m.rows() != n || m.cols() != n)
      throw InvalidArgument(std::string(where) + ": " + field + " must be " + std::to_string(n) + " x " +
                                std::to_string(n) + ", got " + std::to_string(m.rows()) + " x " +
                                std::to_string(m.cols()),
                            field);
    detail::require_finite(m, where, field);
  }
  template <class M>
  static void check_definite(const M& m, bool strict, const char* where, const char* field) {
    const Scalar scale = std::max<Scalar>(m.cwiseAbs().maxCoeff(), 0);
    if (!((m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale))
      throw InvalidArgument(std::string(where) + ": " + field + " must be symmetric", field);
    if (m.rows() == 0) return;
    const Eigen::SelfAdjointEigenSolver<M> es(m, Eigen::EigenvaluesOnly);
    const Scalar lo = es.eigenvalues().minCoeff();
    // Semi-definite up to round-off of the largest eigenvalue; definite strictly above it.
    const Scalar floor = 1e-13 * std::max<Scalar>(es.eigenvalues().cwiseAbs().maxCoeff(), 0);
    if (strict ? !(lo > floor) : !(lo >= -floor))
      throw InvalidArgument(std::string(where) + ": " + field + " must be symmetric positive " +
                                (strict ? "definite" : "semi-definite") + ", got smallest eigenvalue " +
                                detail::fmt(lo),
                            field);
  }
};

}  // namespace finger_lq
