// finger_lq._core: the engine's Python module. Each bind_<concept>.cpp registers one concept.
#include <nanobind/nanobind.h>

#include "bindings.hpp"

namespace nb = nanobind;

NB_MODULE(_core, m) {
  m.doc() = "finger_lq engine (C++/Eigen), bound with nanobind. Use the finger_lq package.";
  m.attr("__version__") = FINGER_LQ_VERSION_INFO;
  finger_lq::python::bind_errors(m);
  finger_lq::python::bind_model(m);
  finger_lq::python::bind_batch(m);
  finger_lq::python::bind_sim(m);
  finger_lq::python::bind_free_terms(m);  // before bind_ilqr: Ilqr's default arguments use its types
  finger_lq::python::bind_ilqr(m);
  finger_lq::python::bind_constrained_lq(m);
  finger_lq::python::bind_lagged(m);
  finger_lq::python::bind_task(m);
}
