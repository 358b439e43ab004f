#pragma once
// Shared helpers for the binding files: input checks that turn bad numpy input into
// finger_lq.InvalidArgument (a ValueError) with a message naming the argument (bind_errors.cpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>

#include <type_traits>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"
#include "finger_lq/model/chain.hpp"

namespace finger_lq::python {

namespace nb = nanobind;

void bind_errors(nb::module_& m);
void bind_model(nb::module_& m);
void bind_batch(nb::module_& m);
void bind_sim(nb::module_& m);
void bind_free_terms(nb::module_& m);
void bind_ilqr(nb::module_& m);
void bind_constrained_lq(nb::module_& m);
void bind_lagged(nb::module_& m);
void bind_task(nb::module_& m);

//! Throws InvalidArgument "<where>: <field> must have size n, got k" / "... must be finite".
template <class V>
void check_vector(const V& v, Eigen::Index n, const char* where, const char* field) {
  detail::require_size(v.size(), n, where, field);
  detail::require_finite(v, where, field);
}

//! A result handed to Python must be finite: finite but huge inputs (theta = 1e308: the sum of two
//! angles overflows, and cos(inf) is NaN) would otherwise come back as NaN without an error (found
//! by the hypothesis property tests, python/tests/test_properties.py).
template <class T>
T finite_result(T value, const char* where) {
  if (!value.allFinite())
    throw NumericalError(std::string(where) + ": the result is not finite (an input too large for double arithmetic?)");
  return value;
}

//! Calls f(chain) with the fixed-size chain for the paper's size n = 3 (Chain<3>: the engine's fixed-size kernels,
//! no heap allocation per evaluation) and with `c` itself otherwise (issue 17, item 1: the engine chosen inside,
//! invisible to the caller). f is generic in the chain type, converts its inputs with the chain's VecN, and returns
//! the same type for both (or nothing). Building the Chain<3> copies the parameters: once per call.
template <class F>
decltype(auto) on_paper_size(const Chain<Dynamic>& c, F&& f) {
  if (c.dof() == 3) return f(Chain<3>(c.params()));
  return f(c);
}

}  // namespace finger_lq::python
