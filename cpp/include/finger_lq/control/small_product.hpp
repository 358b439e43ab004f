#pragma once
//! dst = / += / -= lhs * rhs for the iLQR's passes, with a run-time dispatch of run-time-sized (MatX, VecX)
//! operands to fixed-size kernels when every size is 3 or 6: the paper's finger run-time sized (nu = 3,
//! nx = 6; Python's engine="dynamic", issue 17 item 1).
//!
//! Why: for fixed sizes Eigen evaluates these products coefficient by coefficient, unrolled over the
//! compile-time sizes; for run-time sizes it goes through its GEMV kernel (matrix times vector) or a lazy
//! product with run-time loops (matrix times matrix below its GEMM threshold), several times the arithmetic
//! of a 6 x 6 product (perf: 30 % of an Ilqr<Dynamic> solve of the paper's free phase, against 5 % for
//! Ilqr<3>). Here the operands are mapped as fixed-size matrices (Eigen::Map of their contiguous storage),
//! so the product is the fixed-size one; other sizes, and operands whose sizes are fixed at compile time,
//! take the very Eigen expression as before (the fixed-size engine's code and round-off are unchanged).
#include <type_traits>

#include "finger_lq/fwd.hpp"

namespace finger_lq {
namespace detail {

enum class Accumulate { Set, Add, Sub };

//! A product operand: a plain MatX / VecX, or the transpose of one (x.transpose()).
template <class X>
struct small_operand {
  using Plain = std::remove_const_t<X>;
  static constexpr bool transposed = false;
  static constexpr bool run_time_plain = std::is_same_v<Plain, MatX> || std::is_same_v<Plain, VecX>;
  static const Plain& object(const X& x) { return x; }
};
template <class X>
struct small_operand<Eigen::Transpose<X>> {
  using Plain = std::remove_const_t<X>;
  static constexpr bool transposed = true;
  static constexpr bool run_time_plain = std::is_same_v<Plain, MatX> || std::is_same_v<Plain, VecX>;
  static const Plain& object(const Eigen::Transpose<X>& x) { return x.nestedExpression(); }
};

//! The R x C operand x (R, C its run-time sizes) as a fixed-size map of its storage.
template <int R, int C, class X>
auto fixed_view(const X& x) {
  using Op = small_operand<X>;
  if constexpr (Op::transposed)
    return Eigen::Map<const Mat<C, R>>(Op::object(x).data()).transpose();
  else
    return Eigen::Map<const Mat<R, C>>(x.data());
}

template <Accumulate op, int R, int K, int C, class Dst, class Lhs, class Rhs>
void fixed_product(Dst& dst, const Lhs& lhs, const Rhs& rhs) {
  if constexpr (op == Accumulate::Set) dst.resize(R, C);  // sized already in the solvers: no allocation
  Eigen::Map<Mat<R, C>> d(dst.data());
  const auto l = fixed_view<R, K>(lhs);
  const auto r = fixed_view<K, C>(rhs);
  if constexpr (op == Accumulate::Set)
    d.noalias() = l * r;
  else if constexpr (op == Accumulate::Add)
    d.noalias() += l * r;
  else
    d.noalias() -= l * r;
}

//! dst (op)= lhs * rhs, dst not aliasing an operand (as Eigen's noalias()). lhs and rhs: plain matrices or
//! vectors, or their transposes; for Accumulate::Add / Sub, dst has the product's sizes.
template <Accumulate op, class Dst, class Lhs, class Rhs>
void small_product(Dst& dst, const Lhs& lhs, const Rhs& rhs) {
  if constexpr (std::is_same_v<std::remove_const_t<Dst>, MatX> || std::is_same_v<std::remove_const_t<Dst>, VecX>) {
    if constexpr (small_operand<Lhs>::run_time_plain && small_operand<Rhs>::run_time_plain) {
      const Eigen::Index r = lhs.rows(), k = lhs.cols(), c = rhs.cols();
      auto s36 = [](Eigen::Index s) { return s == 3 || s == 6; };
      if constexpr (Rhs::ColsAtCompileTime == 1) {
        if (s36(r) && s36(k)) {
          switch (int(r == 6) * 2 + int(k == 6)) {
            case 0: return fixed_product<op, 3, 3, 1>(dst, lhs, rhs);
            case 1: return fixed_product<op, 3, 6, 1>(dst, lhs, rhs);
            case 2: return fixed_product<op, 6, 3, 1>(dst, lhs, rhs);
            default: return fixed_product<op, 6, 6, 1>(dst, lhs, rhs);
          }
        }
      } else {
        if (s36(r) && s36(k) && s36(c)) {
          switch (int(r == 6) * 4 + int(k == 6) * 2 + int(c == 6)) {
            case 0: return fixed_product<op, 3, 3, 3>(dst, lhs, rhs);
            case 1: return fixed_product<op, 3, 3, 6>(dst, lhs, rhs);
            case 2: return fixed_product<op, 3, 6, 3>(dst, lhs, rhs);
            case 3: return fixed_product<op, 3, 6, 6>(dst, lhs, rhs);
            case 4: return fixed_product<op, 6, 3, 3>(dst, lhs, rhs);
            case 5: return fixed_product<op, 6, 3, 6>(dst, lhs, rhs);
            case 6: return fixed_product<op, 6, 6, 3>(dst, lhs, rhs);
            default: return fixed_product<op, 6, 6, 6>(dst, lhs, rhs);
          }
        }
      }
    }
  }
  if constexpr (op == Accumulate::Set)
    dst.noalias() = lhs * rhs;
  else if constexpr (op == Accumulate::Add)
    dst.noalias() += lhs * rhs;
  else
    dst.noalias() -= lhs * rhs;
}

//! The three forms by name: dst = lhs rhs, dst += lhs rhs, dst -= lhs rhs.
template <class Dst, class Lhs, class Rhs>
void mul_set(Dst& dst, const Lhs& lhs, const Rhs& rhs) {
  small_product<Accumulate::Set>(dst, lhs, rhs);
}
template <class Dst, class Lhs, class Rhs>
void mul_add(Dst& dst, const Lhs& lhs, const Rhs& rhs) {
  small_product<Accumulate::Add>(dst, lhs, rhs);
}
template <class Dst, class Lhs, class Rhs>
void mul_sub(Dst& dst, const Lhs& lhs, const Rhs& rhs) {
  small_product<Accumulate::Sub>(dst, lhs, rhs);
}

//! dst = (src + src^T) / 2 for a square src (not aliasing dst): the value function's symmetrisation; for a
//! run-time size of 3 or 6 on fixed-size maps, as small_product.
template <class Dst, class Src>
void symmetric_part(Dst& dst, const Src& src) {
  if constexpr (std::is_same_v<Dst, MatX> && std::is_same_v<Src, MatX>) {
    if (src.rows() == 6 || src.rows() == 3) {
      dst.resize(src.rows(), src.rows());
      if (src.rows() == 6) {
        Eigen::Map<Mat<6, 6>>(dst.data()) = Scalar(0.5) * (fixed_view<6, 6>(src) + fixed_view<6, 6>(src).transpose());
      } else {
        Eigen::Map<Mat<3, 3>>(dst.data()) = Scalar(0.5) * (fixed_view<3, 3>(src) + fixed_view<3, 3>(src).transpose());
      }
      return;
    }
  }
  dst = Scalar(0.5) * (src + src.transpose());
}

}  // namespace detail
}  // namespace finger_lq
