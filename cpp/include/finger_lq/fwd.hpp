#pragma once
//! Scalar type, compile-time sizes and Eigen aliases shared by the whole engine.
//!
//! Sizes follow Eigen: a positive number is known at compile time, `Dynamic` (-1) means
//! "chosen at run time". The paper's finger is `Chain<3>`; sweeps over chain length use
//! `Chain<Dynamic>`.
#include <Eigen/Core>
#include <type_traits>

#include "finger_lq/config.hpp"

namespace finger_lq {

using Scalar = double;
constexpr int Dynamic = Eigen::Dynamic;

template <int Rows>
using Vec = Eigen::Matrix<Scalar, Rows, 1>;
template <int Rows, int Cols>
using Mat = Eigen::Matrix<Scalar, Rows, Cols>;

using Vec2 = Vec<2>;
using Mat2 = Mat<2, 2>;
using VecX = Vec<Dynamic>;
using MatX = Mat<Dynamic, Dynamic>;

//! State dimension 2n of x = (theta, thetadot) for n joints (Dynamic stays Dynamic).
constexpr int state_dim(int n) { return n == Dynamic ? Dynamic : 2 * n; }
//! n + 1 (joint positions including the base and the fingertip), Dynamic stays Dynamic.
constexpr int plus_one(int n) { return n == Dynamic ? Dynamic : n + 1; }
//! Sum of two sizes, Dynamic if either is Dynamic.
constexpr int size_sum(int a, int b) { return (a == Dynamic || b == Dynamic) ? Dynamic : a + b; }

//! The most joints a run-time-sized chain (`Chain<Dynamic>`) may have. Its per-evaluation temporaries
//! (the link trigonometry, M(theta), C, J, the solves with M) are Eigen matrices of run-time size with
//! this compile-time bound, so they live on the stack: the Dynamic engine's model calls, iLQR re-solves
//! and simulator steps make no heap allocation, as the fixed-size ones (issue 17, item 1). A longer
//! chain is refused at construction (InvalidArgument naming params.lengths).
inline constexpr int kMaxDynamicJoints = 16;
//! The compile-time bound of a size: the size itself when fixed, else `bound` (a run-time size <= bound).
constexpr int bounded(int n, int bound) { return n == Dynamic ? bound : n; }
//! The most joints of Chain<N> (N itself when fixed).
constexpr int max_joints(int n) { return bounded(n, kMaxDynamicJoints); }

namespace detail {
//! Eigen's default storage options of an R x C matrix (a row vector is row-major), so that a bounded
//! type of fixed sizes is the very type Mat<R, C> (the fixed-size engine's code is unchanged).
constexpr int default_options(int R, int C) {
  return Eigen::AutoAlign | ((R == 1 && C != 1)   ? Eigen::RowMajor
                             : (C == 1 && R != 1) ? Eigen::ColMajor
                                                  : EIGEN_DEFAULT_MATRIX_STORAGE_ORDER_OPTION);
}
}  // namespace detail

//! An R x C matrix whose run-time sizes are at most MaxR x MaxC: stack storage, no heap allocation.
//! For fixed R, C (MaxR = R, MaxC = C) it is Mat<R, C> itself.
template <int R, int C, int MaxR, int MaxC>
using BoundedMat = Eigen::Matrix<Scalar, R, C, detail::default_options(R, C), MaxR, MaxC>;
template <int R, int MaxR>
using BoundedVec = BoundedMat<R, 1, MaxR, 1>;
//! A joint-space vector of Chain<N> (n) and a state of it (2n), bounded for N = Dynamic.
template <int N>
using JointVec = BoundedVec<N, max_joints(N)>;
template <int N>
using StateVec = BoundedVec<state_dim(N), 2 * max_joints(N)>;

//! The most constraints of Constraint<M> (M itself when fixed; a planar fingertip has at most 2).
constexpr int max_constraints(int m) { return bounded(m, 2); }
//! A constraint-space vector (m), bounded for M = Dynamic.
template <int M>
using ConstraintVec = BoundedVec<M, max_constraints(M)>;

//! How the engine takes a vector argument of size R: by reference to Vec<R> when R is fixed (as
//! before), as an Eigen::Ref when it is Dynamic, so that a VecX, a bounded vector or a segment of one
//! binds without a copy (a plain `const VecX&` would copy a bounded temporary onto the heap). Not a
//! deduced context, as no_deduce below.
namespace detail {
template <int R>
struct vec_in {
  using type = Vec<R>;
};
template <>
struct vec_in<Dynamic> {
  using type = Eigen::Ref<const Vec<Dynamic>>;
};
}  // namespace detail
template <int R>
using VecIn = typename detail::vec_in<R>::type;

//! Blocks template argument deduction, so a function templated on the chain's N accepts any
//! Eigen expression for its vector arguments (`free_dynamics(chain, VecX::Zero(6), u)`).
template <class T>
struct type_identity {
  using type = T;
};
template <class T>
using no_deduce = typename type_identity<T>::type;

template <int N>
class Chain;
template <int M>
class Constraint;

}  // namespace finger_lq
