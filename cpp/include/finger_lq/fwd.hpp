#pragma once
//! Scalar type, compile-time sizes and Eigen aliases shared by the whole engine.
//!
//! Sizes follow Eigen: a positive number is known at compile time, `Dynamic` (-1) means
//! "chosen at run time". The paper's finger is `Chain<3>`; sweeps over chain length use
//! `Chain<Dynamic>`.
#include <Eigen/Core>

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
