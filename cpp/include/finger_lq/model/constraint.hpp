#pragma once
//! Holonomic constraints on the fingertip, Phi(p) = 0 (eq. 3), with Phi: R^2 -> R^m.
//!
//! The constraints here are affine, Phi(p) = N p - b: a line (m = 1; the paper's eq. 52 is
//! the line x = 0, normal (1, 0), offset 0) and a pinned fingertip (m = 2). For an affine
//! Phi the curvature term of the acceleration-level constraint, pdot^T (d^2 Phi/dp^2) pdot,
//! is zero; `curvature()` is still part of the interface so that the dynamics code does
//! not assume it.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <type_traits>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! m affine constraints Phi(p) = N p - b on the fingertip (M = m, or Dynamic).
template <int M>
class Constraint {
 public:
  static constexpr int Count = M;
  //! The results' types: Vec<M>, Mat<M, 2> for a fixed M; for M = Dynamic the same run-time sizes bounded
  //! by 2 (a planar fingertip has at most two independent constraints), on the stack (fwd.hpp).
  using VecM = ConstraintVec<M>;
  using MatM2 = BoundedMat<M, 2, max_constraints(M), 2>;

  //! General affine constraint: `normal` (m x 2) of full row rank, `offset` (m).
  Constraint(const Mat<M, 2>& normal, const Vec<M>& offset) {
    // Checked before they are stored: the bounded members hold at most two rows.
    detail::require(normal.rows() >= 1 && normal.rows() <= 2,
                    "Constraint: normal must have 1 or 2 rows (m constraints on a planar fingertip), got " +
                        std::to_string(normal.rows()));
    detail::require_size(offset.size(), normal.rows(), "Constraint", "offset");
    normal_ = normal;
    offset_ = offset;
    detail::require_finite(normal_, "Constraint", "normal");
    detail::require_finite(offset_, "Constraint", "offset");
    for (Eigen::Index i = 0; i < normal_.rows(); ++i)
      detail::require(normal_.row(i).norm() > 0, "Constraint: normal row " + std::to_string(i) + " must be non-zero");
    // Two rows must be independent: smin <= 1e-12 smax of the 2 x 2 normal counts as rank 1.
    if (normal_.rows() == 2 && !rows_independent(normal_))
      throw InvalidArgument("Constraint: normal rows must be linearly independent (rank " +
                            std::to_string(normal_.rows()) + "), got rank 1");
    if constexpr (M == Dynamic) {
      if (normal_.rows() == 1)
        twin1_ = std::make_shared<const Constraint<1>>(Mat<1, 2>(normal_), Vec<1>(offset_));
      else
        twin2_ = std::make_shared<const Constraint<2>>(Mat<2, 2>(normal_), Vec<2>(offset_));
    }
  }

  //! For a run-time count m (M = Dynamic), the same constraint with m fixed (Constraint<1> or <2>, built at
  //! construction, shared by copies); else null. contact_dynamics dispatches a run-time-sized chain of three links
  //! on a run-time-sized constraint to the fixed-size code through it (as Chain::fixed_size_twin).
  const Constraint<1>* fixed_size_twin1() const {
    if constexpr (M == Dynamic)
      return twin1_.get();
    else
      return nullptr;
  }
  const Constraint<2>* fixed_size_twin2() const {
    if constexpr (M == Dynamic)
      return twin2_.get();
    else
      return nullptr;
  }

  //! The line {p : n . p = offset} with normal n != 0 (normalised here, offset scaled with it,
  //! so Phi is the signed distance). Phi < 0 is the free side.
  static Constraint line(const Vec2& normal, Scalar offset) {
    static_assert(M == 1 || M == Dynamic, "Constraint::line has m = 1");
    detail::require_finite(normal, "Constraint::line", "normal");
    detail::require(std::isfinite(offset), "Constraint::line: offset must be finite, got " + detail::fmt(offset));
    const Scalar len = normal.norm();
    detail::require(len > 0, "Constraint::line: normal must be non-zero, got (0, 0)");
    Mat<M, 2> N(1, 2);
    N.row(0) = normal.transpose() / len;
    Vec<M> b(1);
    b[0] = offset / len;
    return Constraint(N, b);
  }

  //! The fingertip pinned at `point`: Phi(p) = p - point (m = 2).
  static Constraint pinned(const Vec2& point) {
    static_assert(M == 2 || M == Dynamic, "Constraint::pinned has m = 2");
    detail::require_finite(point, "Constraint::pinned", "point");
    return Constraint(Mat<M, 2>::Identity(2, 2), point);
  }

  //! The paper's surface (eq. 52): the line x = 0, Phi(p) = p_x.
  static Constraint paper_surface() { return line(Vec2(1, 0), 0); }

  int count() const { return static_cast<int>(normal_.rows()); }

  //! Phi(p) [m] (m).
  VecM value(const Vec2& p) const { return normal_ * p - offset_; }
  //! dPhi/dp (m x 2), constant for an affine constraint.
  const MatM2& jacobian() const { return normal_; }
  //! pdot^T (d^2 Phi_i/dp^2) pdot [m/s^2] (m): zero for an affine constraint.
  VecM curvature(const Vec2& /*p*/, const Vec2& /*pdot*/) const { return VecM::Zero(count()); }
  //! The offset b [m] (m).
  const VecM& offset() const { return offset_; }

 private:
  // smin > 1e-12 smax for a 2 x 2 matrix, its singular values in closed form after scaling by its
  // largest entry (no overflow): f = ||a||_F^2, d = |det a|, smax^2 = (f + sqrt(f^2 - 4 d^2)) / 2,
  // smin = d / smax. Not by an SVD: this runs once per constraint, and JacobiSVD cost every file that
  // builds a constraint its compile (and GCC's -Wmaybe-uninitialized inside Eigen).
  static bool rows_independent(const MatM2& m) {
    if constexpr (M == 1) {
      return true;  // one row: independent (it is non-zero, checked above)
    } else {
      const Scalar scale = m.cwiseAbs().maxCoeff();
      if (!(scale > 0)) return false;
      const MatM2 a = m / scale;
      const Scalar f = a.squaredNorm(), d = std::abs(a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0));
      const Scalar smax = std::sqrt((f + std::sqrt(std::max<Scalar>(f * f - 4 * d * d, 0))) / 2);
      return d / smax > 1e-12 * smax;
    }
  }
  MatM2 normal_;  // dPhi/dp (m x 2)
  VecM offset_;   // b [m] (m)
  struct NoTwin {};
  std::conditional_t<M == Dynamic, std::shared_ptr<const Constraint<1>>, NoTwin> twin1_{};
  std::conditional_t<M == Dynamic, std::shared_ptr<const Constraint<2>>, NoTwin> twin2_{};
};

}  // namespace finger_lq
