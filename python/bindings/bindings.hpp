#pragma once
// Shared helpers for the binding files: input checks that turn bad numpy input into
// finger_lq.InvalidArgument (a ValueError) with a message naming the argument (bind_errors.cpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq::python {

namespace nb = nanobind;

void bind_errors(nb::module_& m);
void bind_model(nb::module_& m);
void bind_batch(nb::module_& m);
void bind_sim(nb::module_& m);
void bind_ilqr(nb::module_& m);
void bind_constrained_lq(nb::module_& m);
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

}  // namespace finger_lq::python
