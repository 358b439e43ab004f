// Batched model evaluation for analysis and plotting: M, C, J, the fingertip and the free dynamics F with its
// Jacobians for K states (rows of a (K, 2n) array) in one call, a loop over the rows in C++. Each row goes
// through the very code of the per-state call (Chain.mass_matrix, free_dynamics, ...) on the same engine (the
// fixed-size one for n = 3, no heap allocation per row; else the run-time-sized one), so that row k of a
// batched result equals the per-state result at row k bit for bit. Arrays come back C-ordered, (K, ...).
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/tuple.h>

#include <memory>
#include <optional>
#include <string>
#include <type_traits>

#include "bindings.hpp"
#include "finger_lq/model/chain.hpp"
#include "finger_lq/model/dynamics.hpp"

namespace finger_lq::python {

namespace {

using ChainX = Chain<Dynamic>;
using Rows = Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using Array = nb::ndarray<nb::numpy, double>;

std::string shape_text(const nb::handle& arr) {
  std::string out = "(";
  const nb::tuple shape = nb::borrow<nb::tuple>(arr.attr("shape"));
  for (std::size_t i = 0; i < shape.size(); ++i)
    out += (i ? ", " : "") + std::to_string(nb::cast<long>(shape[i])) + (shape.size() == 1 ? "," : "");
  return out + ")";
}

//! A (K, cols) float64 input as a C-ordered array (converted by numpy: lists, ints and any memory order
//! are accepted) and a row-major view of it. `widths`: the accepted numbers of columns; `rows`: the
//! required K, or -1 for any. Bad input: InvalidArgument naming the argument and the expected shape.
class RowsArg {
 public:
  RowsArg(nb::handle obj, const char* where, const char* arg, std::initializer_list<long> widths,
          const std::string& expected, long rows = -1) {
    try {
      array_ = nb::module_::import_("numpy").attr("ascontiguousarray")(obj, nb::arg("dtype") = "float64");
    } catch (nb::python_error& e) {
      if (!e.matches(PyExc_ValueError) && !e.matches(PyExc_TypeError)) throw;
      throw InvalidArgument(
          std::string(where) + ": " + arg + " must be a " + expected + " array of numbers (" + e.what() + ")", arg);
    }
    const long ndim = nb::cast<long>(array_.attr("ndim"));
    const nb::tuple shape = nb::borrow<nb::tuple>(array_.attr("shape"));
    const long K = ndim == 2 ? nb::cast<long>(shape[0]) : -1, cols = ndim == 2 ? nb::cast<long>(shape[1]) : -1;
    bool ok = ndim == 2 && (rows < 0 || K == rows);
    if (ok) {
      ok = false;
      for (long w : widths) ok = ok || cols == w;
    }
    if (!ok)
      throw InvalidArgument(
          std::string(where) + ": " + arg + " must have shape " + expected + ", got " + shape_text(array_), arg);
    const auto view = nb::cast<nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>>(array_);
    map_ = std::make_unique<Rows>(view.data(), K, cols);
    detail::require_finite(*map_, where, arg);
  }
  const Rows& rows() const { return *map_; }

 private:
  nb::object array_;  // owns the data map_ views
  std::unique_ptr<Rows> map_;
};

//! A C-ordered (K, r) or (K, r, c) float64 result filled row by row, handed to numpy without a copy.
class Out {
 public:
  Out(Eigen::Index K, Eigen::Index r, Eigen::Index c = 0)
      : K_(static_cast<std::size_t>(K)),
        r_(static_cast<std::size_t>(r)),
        c_(static_cast<std::size_t>(c)),
        data_(new double[K_ * r_ * (c_ ? c_ : 1)]) {}
  //! Row k of a (K, r) result: a vector of size r; of a (K, r, c) result: an r x c matrix.
  template <class A>
  void set(Eigen::Index k, const A& a) {
    const std::size_t cols = c_ ? c_ : 1, base = static_cast<std::size_t>(k) * r_ * cols;
    for (std::size_t i = 0; i < r_; ++i)
      for (std::size_t j = 0; j < cols; ++j)
        data_[base + i * cols + j] = a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  }
  Array release() {
    double* p = data_.release();
    nb::capsule owner(p, [](void* q) noexcept { delete[] static_cast<double*>(q); });
    if (c_) return Array(p, {K_, r_, c_}, owner);
    return Array(p, {K_, r_}, owner);
  }

 private:
  std::size_t K_, r_, c_;
  std::unique_ptr<double[]> data_;
};

//! The per-state binding's check of a result (finite_result), naming the row.
template <class T>
const T& finite_row(const T& value, const char* where, Eigen::Index k) {
  if (!value.allFinite())
    throw NumericalError(std::string(where) + ": the result at row " + std::to_string(k) +
                         " is not finite (an input too large for double arithmetic?)");
  return value;
}

std::string states(int n) { return "(K, " + std::to_string(2 * n) + ")"; }
std::string states_or_postures(int n) {
  return "(K, " + std::to_string(2 * n) + ") (states x = (theta, thetadot)) or (K, " + std::to_string(n) +
         ") (postures theta)";
}

//! A posture-only quantity f(theta) (r,) or (r, c) for each row of x: (K, 2n) states or (K, n) postures.
template <class F>
Array posture_batch(const ChainX& c, nb::handle x, const char* where, Eigen::Index r, Eigen::Index cols, F f) {
  const int n = c.dof();
  const RowsArg in(x, where, "x", {2L * n, long(n)}, states_or_postures(n));
  const Rows& X = in.rows();
  Out out(X.rows(), r, cols);
  {
    nb::gil_scoped_release release;
    on_paper_size(c, [&](const auto& chain) {
      using V = typename std::decay_t<decltype(chain)>::VecN;
      for (Eigen::Index k = 0; k < X.rows(); ++k) {
        const V q = X.row(k).head(n).transpose();
        out.set(k, finite_row(f(chain, q), where, k));
      }
    });
  }
  return out.release();
}

constexpr const char* kStatesDoc =
    "x: (K, 2n) states (theta, thetadot) [rad, rad/s] or (K, n) postures theta [rad], any array-like.";

}  // namespace

void bind_batch(nb::module_& m) {
  nb::class_<ChainX> chain = nb::borrow<nb::class_<ChainX>>(nb::type<ChainX>());
  chain
      .def(
          "mass_matrix_batch",
          [](const ChainX& c, nb::handle x) {
            return posture_batch(c, x, "Chain.mass_matrix_batch", c.dof(), c.dof(),
                                 [](const auto& chain, const auto& q) { return chain.mass_matrix(q); });
          },
          nb::arg("x"),
          (std::string("M(theta) for each row [kg m^2] (K, n, n), as Chain.mass_matrix row by row. ") + kStatesDoc)
              .c_str())
      .def(
          "jacobian_batch",
          [](const ChainX& c, nb::handle x) {
            return posture_batch(c, x, "Chain.jacobian_batch", 2, c.dof(),
                                 [](const auto& chain, const auto& q) { return chain.jacobian(q); });
          },
          nb::arg("x"),
          (std::string("J(theta) = dH/dtheta for each row [m/rad] (K, 2, n), as Chain.jacobian row by row. ") +
           kStatesDoc)
              .c_str())
      .def(
          "fingertip_batch",
          [](const ChainX& c, nb::handle x) {
            return posture_batch(c, x, "Chain.fingertip_batch", 2, 0,
                                 [](const auto& chain, const auto& q) { return chain.fingertip(q); });
          },
          nb::arg("x"),
          (std::string("Fingertip p = H(theta) for each row [m] (K, 2), as Chain.fingertip row by row. ") + kStatesDoc)
              .c_str())
      .def(
          "coriolis_batch",
          [](const ChainX& c, nb::handle x) {
            const char* where = "Chain.coriolis_batch";
            const int n = c.dof();
            const RowsArg in(x, where, "x", {2L * n}, states(n));
            const Rows& X = in.rows();
            Out out(X.rows(), n);
            {
              nb::gil_scoped_release release;
              on_paper_size(c, [&](const auto& chain) {
                using V = typename std::decay_t<decltype(chain)>::VecN;
                for (Eigen::Index k = 0; k < X.rows(); ++k) {
                  const V q = X.row(k).head(n).transpose(), qd = X.row(k).tail(n).transpose();
                  out.set(k, finite_row(chain.coriolis(q, qd), where, k));
                }
              });
            }
            return out.release();
          },
          nb::arg("x"),
          "C(theta, thetadot) for each row [N m] (K, n), as Chain.coriolis row by row. x: (K, 2n) states.");

  m.def(
      "free_dynamics_batch",
      [](const ChainX& c, nb::handle x, nb::handle u, bool jacobians) {
        const char* where = "free_dynamics_batch";
        const int n = c.dof();
        const RowsArg xin(x, where, "x", {2L * n}, states(n));
        const Rows& X = xin.rows();
        const RowsArg uin(u, where, "u", {long(n)},
                          "(" + std::to_string(X.rows()) + ", " + std::to_string(n) + ") (one row per row of x)",
                          X.rows());
        const Rows& U = uin.rows();
        Out xdot(X.rows(), 2 * n);
        std::optional<Out> Fx, Fu;
        if (jacobians) {
          Fx.emplace(X.rows(), 2 * n, 2 * n);
          Fu.emplace(X.rows(), 2 * n, n);
        }
        {
          nb::gil_scoped_release release;
          on_paper_size(c, [&](const auto& chain) {
            constexpr int N = std::decay_t<decltype(chain)>::Joints;
            Mat<state_dim(N), state_dim(N)> A;
            Mat<state_dim(N), N> B;
            for (Eigen::Index k = 0; k < X.rows(); ++k) {
              const Vec<state_dim(N)> xk = X.row(k).transpose();
              const Vec<N> uk = U.row(k).transpose();
              // The per-state free_dynamics binding's two calls, as it makes them, on the same engine.
              if (jacobians) {
                xdot.set(k, finite_row(free_dynamics(chain, xk, uk, &A, &B), where, k));
                Fx->set(k, A);
                Fu->set(k, B);
              } else {
                xdot.set(k, finite_row(free_dynamics(chain, xk, uk), where, k));
              }
            }
          });
        }
        return std::make_tuple(xdot.release(), Fx ? std::optional<Array>(Fx->release()) : std::nullopt,
                               Fu ? std::optional<Array>(Fu->release()) : std::nullopt);
      },
      nb::arg("chain"), nb::arg("x"), nb::arg("u"), nb::arg("jacobians") = false,
      "free_dynamics for each row: xdot = F(x, u) (eq. 6). x: (K, 2n) states, u: (K, n) torques [N m].\n"
      "Returns (xdot (K, 2n), F_x (K, 2n, 2n) or None, F_u (K, 2n, n) or None), row k equal to\n"
      "free_dynamics(chain, x[k], u[k], jacobians).");
}

}  // namespace finger_lq::python
