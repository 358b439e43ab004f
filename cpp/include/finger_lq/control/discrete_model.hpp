#pragma once
//! Discrete-time models x_{k+1} = f(x_k, u_k) for the iLQR solver, with the Jacobians of eq. 8
//! (A = df/dx, B = df/du) and, for full DDP, the second derivatives of f contracted with a
//! covector p (the value gradient at k+1).
//!
//! A model provides: `static constexpr int NX, NU`; `nx()`, `nu()`;
//!   `void step(x, u, dt, x_next, A*, B*) const` (A, B optional) and
//!   `void second_order(x, u, dt, p, Hxx, Hux) const` with Hxx = sum_i p_i d2f_i/dx2 (nx x nx) and
//!   Hux = sum_i p_i d2f_i/dudx (nu x nx); d2f/du2 must be zero (both models here are affine in u).
#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/dynamics.hpp"
#include "finger_lq/model/numdiff.hpp"

namespace finger_lq {

namespace detail {
//! Hxx = sum_i p_i d2f_i/dx2 and Hux = sum_i p_i d2f_i/dudx of a model's step, by central
//! differences in x of its analytic Jacobians (the reference the analytic second_order is tested
//! against; a model without analytic second derivatives may use it): column j = (A(x + h e_j)^T p - A(x - h e_j)^T p) / 2h.
template <class Model>
void second_order_by_differences(const Model& model, const typename Model::VecS& x, const typename Model::VecU& u,
                                 Scalar dt, const typename Model::VecS& p, typename Model::MatSS& Hxx,
                                 typename Model::MatUS& Hux) {
  const int nx = model.nx(), nu = model.nu();
  Hxx.resize(nx, nx);
  Hux.resize(nu, nx);
  typename Model::VecS xp = x, xn(nx);
  typename Model::MatSS Ap(nx, nx), Am(nx, nx);
  typename Model::MatSU Bp(nx, nu), Bm(nx, nu);
  const Scalar eps = default_numdiff_step();
  for (int j = 0; j < nx; ++j) {
    const Scalar h = eps * std::max<Scalar>(1, std::abs(x[j]));
    xp[j] = x[j] + h;
    model.step(xp, u, dt, xn, &Ap, &Bp);
    xp[j] = x[j] - h;
    model.step(xp, u, dt, xn, &Am, &Bm);
    xp[j] = x[j];
    Hxx.col(j).noalias() = (Ap - Am).transpose() * p / (2 * h);
    Hux.col(j).noalias() = (Bp - Bm).transpose() * p / (2 * h);
  }
  Ap = Scalar(0.5) * (Hxx + Hxx.transpose());
  Hxx = Ap;
}
}  // namespace detail

//! The chain's free dynamics (eq. 6) under explicit Euler, x_{k+1} = x_k + dt F(x_k, u_k) (eq. 8).
template <int N>
class EulerChainModel {
 public:
  static constexpr int NX = state_dim(N);
  static constexpr int NU = N;
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatSS = Mat<NX, NX>;
  using MatSU = Mat<NX, NU>;
  using MatUS = Mat<NU, NX>;
  //! A's top block row is [I, dt I] and B's is 0 (step below): the iLQR's backward passes use only the
  //! bottom rows (euler_blocks.hpp).
  static constexpr bool kExplicitEulerBlocks = true;

  explicit EulerChainModel(const Chain<N>& chain) : chain_(chain) {}

  int nx() const { return 2 * chain_.dof(); }
  int nu() const { return chain_.dof(); }
  const Chain<N>& chain() const { return chain_; }

  //! x_next = x + dt F(x, u); A = I + dt dF/dx (nx x nx), B = dt dF/du (nx x nu) when non-null (eq. 8).
  void step(const VecS& x, const VecU& u, Scalar dt, VecS& x_next, MatSS* A = nullptr, MatSU* B = nullptr) const;

  //! Hxx = sum_i p_i d2f_i/dx2 (nx x nx, symmetric), Hux = sum_i p_i d2f_i/dudx (nu x nx), analytic.
  //! p^T f = p^T x + dt p_q^T thetadot + dt p_v^T thetaddot, so only thetaddot's second derivatives,
  //! contracted with dt p_v, remain (free_dynamics_second_order). d2f/du2 = 0 exactly, because
  //! thetaddot = M^-1 (u - C - G) is affine in u.
  void second_order(const VecS& x, const VecU& u, Scalar dt, const VecS& p, MatSS& Hxx, MatUS& Hux) const {
    const int n = chain_.dof();
    const JointVec<N> c = dt * p.tail(n);  // bounded for Dynamic: no heap temporary
    free_dynamics_second_order(chain_, x, u, c, Hxx, Hux);
  }

 private:
  Chain<N> chain_;
};

// EulerChainModel: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int N>
auto EulerChainModel<N>::step(const VecS& x, const VecU& u, Scalar dt, VecS& x_next, MatSS* A, MatSU* B) const -> void {
  x_next = x + dt * free_dynamics(chain_, x, u, A, B);
  if (A) {
    *A *= dt;
    A->diagonal().array() += 1;
  }
  if (B) *B *= dt;
}

//! The chain's free dynamics under semi-implicit (symplectic) Euler: v' = v + dt a(q, v, u),
//! q' = q + dt v'. Not the paper's scheme; it is Crocoddyl's IntegratedActionModelEuler, here so
//! that the benchmark compares the two solvers on the same discrete problem.
template <int N>
class SemiImplicitEulerChainModel {
 public:
  static constexpr int NX = state_dim(N);
  static constexpr int NU = N;
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatSS = Mat<NX, NX>;
  using MatSU = Mat<NX, NU>;
  using MatUS = Mat<NU, NX>;

  explicit SemiImplicitEulerChainModel(const Chain<N>& chain) : chain_(chain) {}

  int nx() const { return 2 * chain_.dof(); }
  int nu() const { return chain_.dof(); }
  const Chain<N>& chain() const { return chain_; }

  //! x_next = (q + dt v', v') with v' = v + dt a; A (nx x nx), B (nx x nu) when non-null.
  void step(const VecS& x, const VecU& u, Scalar dt, VecS& x_next, MatSS* A = nullptr, MatSU* B = nullptr) const;

  //! As EulerChainModel::second_order, analytic: p^T x_next = p_q^T (q + dt v + dt^2 a) + p_v^T (v + dt a),
  //! so the acceleration's second derivatives are contracted with dt p_v + dt^2 p_q.
  void second_order(const VecS& x, const VecU& u, Scalar dt, const VecS& p, MatSS& Hxx, MatUS& Hux) const {
    const int n = chain_.dof();
    const JointVec<N> c = dt * p.tail(n) + dt * dt * p.head(n);
    free_dynamics_second_order(chain_, x, u, c, Hxx, Hux);
  }

 private:
  Chain<N> chain_;
};

// SemiImplicitEulerChainModel: member definitions, out of the class so that they are not inline: the extern
// template declarations below then keep other translation units from compiling them (config.hpp).

template <int N>
auto SemiImplicitEulerChainModel<N>::step(const VecS& x, const VecU& u, Scalar dt, VecS& x_next, MatSS* A,
                                          MatSU* B) const -> void {
  const int n = chain_.dof();
  const StateVec<N> xdot = free_dynamics(chain_, x, u, A, B);
  x_next.resize(2 * n);
  x_next.tail(n) = x.tail(n) + dt * xdot.tail(n);
  x_next.head(n) = x.head(n) + dt * x_next.tail(n);
  if (A) {  // F_x = [0 I; a_q a_v] -> dv'/dx = [0 I] + dt [a_q a_v], dq'/dx = [I 0] + dt dv'/dx
    A->bottomRows(n) *= dt;
    A->bottomRightCorner(n, n).diagonal().array() += 1;
    A->topRows(n) = dt * A->bottomRows(n);
    A->topLeftCorner(n, n).diagonal().array() += 1;
  }
  if (B) {  // F_u = [0; a_u] -> dv'/du = dt a_u, dq'/du = dt^2 a_u
    B->bottomRows(n) *= dt;
    B->topRows(n) = dt * B->bottomRows(n);
  }
}

//! A linear (affine) discrete system x_{k+1} = A x_k + B u_k + c, time-invariant; dt is ignored
//! by the dynamics (it is already discrete) but still weights the running cost.
template <int NX_, int NU_>
class LinearModel {
 public:
  static constexpr int NX = NX_;
  static constexpr int NU = NU_;
  using VecS = Vec<NX>;
  using VecU = Vec<NU>;
  using MatSS = Mat<NX, NX>;
  using MatSU = Mat<NX, NU>;
  using MatUS = Mat<NU, NX>;

  //! A (nx x nx), B (nx x nu), c (nx): InvalidArgument on mismatched sizes or non-finite entries.
  LinearModel(const MatSS& A, const MatSU& B, const VecS& c) : A_(A), B_(B), c_(c) {
    detail::require_size(A_.cols(), A_.rows(), "LinearModel", "A (columns)");
    detail::require_size(B_.rows(), A_.rows(), "LinearModel", "B (rows)");
    detail::require_size(c_.size(), A_.rows(), "LinearModel", "c");
    detail::require_finite(A_, "LinearModel", "A");
    detail::require_finite(B_, "LinearModel", "B");
    detail::require_finite(c_, "LinearModel", "c");
  }

  int nx() const { return static_cast<int>(A_.rows()); }
  int nu() const { return static_cast<int>(B_.cols()); }

  void step(const VecS& x, const VecU& u, Scalar /*dt*/, VecS& x_next, MatSS* A = nullptr, MatSU* B = nullptr) const {
    x_next.noalias() = A_ * x;
    x_next.noalias() += B_ * u;
    x_next += c_;
    if (A) *A = A_;
    if (B) *B = B_;
  }

  //! A linear model has no second derivatives.
  void second_order(const VecS&, const VecU&, Scalar, const VecS&, MatSS& Hxx, MatUS& Hux) const {
    Hxx.setZero(nx(), nx());
    Hux.setZero(nu(), nx());
  }

 private:
  MatSS A_;  // (nx x nx)
  MatSU B_;  // (nx x nu)
  VecS c_;   // (nx)
};

// Explicit instantiations for n = 3 and Dynamic: declared extern here, defined once in the library
// (config.hpp, cpp/src/instantiate/).
#define FINGER_LQ_DISCRETE_MODEL_INSTANTIATIONS(EXTERN, N) EXTERN template class EulerChainModel<N>;
#if FINGER_LQ_EXTERN_TEMPLATES
FINGER_LQ_DISCRETE_MODEL_INSTANTIATIONS(extern, 3)
FINGER_LQ_DISCRETE_MODEL_INSTANTIATIONS(extern, Dynamic)
#endif

}  // namespace finger_lq
