// The engine's two exception types (errors.hpp) raised as finger_lq.errors.InvalidArgument (a ValueError)
// and finger_lq.errors.NumericalError (a RuntimeError), with what the C++ side knows as attributes: the
// field of a bad input; what failed, and the ranks of a rank loss. The classes are Python's
// (python/finger_lq/errors.py: documented, picklable); they are looked up when an error is raised, so that
// the module holds no Python object in a static (which nanobind would report as leaked at exit).
#include <nanobind/nanobind.h>

#include <exception>

#include "bindings.hpp"

namespace finger_lq::python {

namespace {

nb::object none_if_empty(const std::string& s) { return s.empty() ? nb::none() : nb::object(nb::str(s.c_str())); }
nb::object none_if_negative(int v) { return v < 0 ? nb::none() : nb::object(nb::int_(v)); }

//! Raises finger_lq.errors.<name>(message, *extra); the plain `fallback` if that class cannot be had.
template <class... Extra>
void raise_as(const char* name, PyObject* fallback, const char* message, Extra&&... extra) {
  try {
    nb::object cls = nb::module_::import_("finger_lq.errors").attr(name);
    nb::object exc = cls(message, std::forward<Extra>(extra)...);
    PyErr_SetObject(cls.ptr(), exc.ptr());
  } catch (const nb::python_error&) {  // the package is not importable: still the right builtin type
    PyErr_SetString(fallback, message);
  }
}

}  // namespace

void bind_errors(nb::module_&) {
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const InvalidArgument& e) {
      raise_as("InvalidArgument", PyExc_ValueError, e.what(), none_if_empty(e.field()));
    } catch (const NumericalError& e) {
      raise_as("NumericalError", PyExc_RuntimeError, e.what(), none_if_empty(e.quantity()), none_if_negative(e.rank()),
               none_if_negative(e.expected_rank()));
    }
  });
}

}  // namespace finger_lq::python
