// Binds the tapping task (task.hpp, task_config.hpp) and its file front end (io/): TaskConfig,
// load_task / load_task_yaml, run_task, TaskResult (series without a copy), task_schema.
// The same config gives the same numbers, and write() the same bytes, as the CLI.
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <sstream>

#include "bindings.hpp"
#include "finger_lq/task.hpp"
#include "io/task_output.hpp"
#include "io/task_yaml.hpp"
#include "repr.hpp"

namespace finger_lq::python {

namespace {
constexpr double kDeg = M_PI / 180.0;

using RoMatrix = nb::ndarray<nb::numpy, const double, nb::ndim<2>, nb::f_contig>;
using RoVector = nb::ndarray<nb::numpy, const double, nb::ndim<1>>;

// A read-only view of a column-major matrix owned by the bound object (rv_policy::reference_internal).
RoMatrix view(const MatX& m) {
  return RoMatrix(m.data(), {static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols())}, nb::handle());
}

Eigen::Index column_index(const TaskResult& r, const std::string& name) {
  for (std::size_t i = 0; i < r.columns.size(); ++i)
    if (r.columns[i] == name) return static_cast<Eigen::Index>(i);
  std::string all;
  for (const auto& c : r.columns) all += (all.empty() ? "" : ", ") + c;
  throw InvalidArgument("TaskResult.column: no column '" + name + "'; the columns are " + all);
}

void set_checked_angles(TaskConfig& c, VecX TaskConfig::*field, const VecX& deg, const char* key) {
  detail::require_finite(deg, "TaskConfig", key);
  c.*field = deg * kDeg;
}
//! A path argument as Python users pass it: str or os.PathLike (pathlib.Path), through os.fspath.
std::string path_arg(const nb::handle& path, const char* what) {
  nb::object p = nb::module_::import_("os").attr("fspath")(path);
  if (!nb::isinstance<nb::str>(p))
    throw nb::type_error((std::string(what) + ": expected a str or os.PathLike path, got bytes").c_str());
  return nb::cast<std::string>(p);
}

std::string repr(const TaskConfig& c) {
  Repr r("TaskConfig");
  r("n", c.dof())("dt", c.dt)("t_contact", c.t_contact)("t_switch", c.t_switch)("t_final", c.t_final)(
      "free_mode", to_string(c.free_mode))("contact_model", to_string(c.contact_model));
  if (c.lambda_ref)
    r("lambda_ref", *c.lambda_ref);
  else
    r("lambda_ref", "None");
  return r("contact_horizon", to_string(c.contact_horizon)).str();
}

std::string repr(const TaskResult& r) {
  const TaskSummary& s = r.summary;
  return Repr("TaskResult")("ok", r.ok())("rows", r.series.rows())("ilqr_status", to_string(s.ilqr_status))(
             "ilqr_iterations", s.ilqr_iterations)("sim_status", to_string(s.sim_status))(
             "contact_time", s.contact_time)("final_lambda", s.final_lambda)
      .str();
}

//! The series as a pandas DataFrame (a copy): float64 columns, the codes step, phase and controller as int64,
//! pulling as bool. ImportError saying how to install pandas where it is not.
nb::object to_pandas(const TaskResult& r) {
  nb::object pd;
  try {
    pd = nb::module_::import_("pandas");
  } catch (nb::python_error& e) {
    if (!e.matches(PyExc_ImportError)) throw;
    throw nb::import_error(
        "TaskResult.to_pandas needs pandas, which is not installed: pip install 'finger_lq[pandas]' "
        "(or pip install pandas)");
  }
  nb::dict data;
  for (std::size_t j = 0; j < r.columns.size(); ++j) {
    const std::string& name = r.columns[j];
    nb::object col = nb::cast(VecX(r.series.col(static_cast<Eigen::Index>(j))));
    if (name == "step" || name == "phase" || name == "controller") col = col.attr("astype")("int64");
    if (name == "pulling") col = col.attr("astype")("bool");
    data[name.c_str()] = col;
  }
  return pd.attr("DataFrame")(data);
}

//! A setter for an enum field that takes only that enum: nanobind's conversion also took True and 1.
template <class E, class Field>
auto strict_enum_setter(Field TaskConfig::*field, const char* name) {
  return [field, name](TaskConfig& c, nb::handle v) {
    if (!nb::isinstance<E>(v)) {
      const std::string type = nb::cast<std::string>(nb::handle(v.type()).attr("__name__"));
      const std::string expected = nb::cast<std::string>(nb::type<E>().attr("__name__"));
      throw nb::type_error((std::string(name) + ": expected a " + expected + ", got " + type).c_str());
    }
    c.*field = nb::cast<E>(v);
  };
}

}  // namespace

void bind_task(nb::module_& m) {
  nb::enum_<ContactHorizon> horizon(m, "ContactHorizon", "Design window of Theorem 2 in the task.");
  for (ContactHorizon value : kContactHorizons)  // the names: to_string's, as in task files
    horizon.value(to_string(value), value,
                  value == ContactHorizon::SwitchToEnd ? "t_switch .. t_final (default)"
                                                       : "t_contact .. t_final, as the paper designs it");

  nb::enum_<ContactSwitch> contact_switch(m, "ContactSwitch",
                                          "When the contact controller takes over (contact_phase.switch).");
  for (ContactSwitch value : kContactSwitches)
    contact_switch.value(to_string(value), value,
                         value == ContactSwitch::Time ? "at t_switch, the paper's (default)"
                                                      : "at a sensed touchdown if before t_switch, about the equilibrium there");

  nb::enum_<ClearanceMethod> clearance_method(m, "ClearanceMethod",
                                              "How the free phase keeps its clearance (free_phase.clearance_method).");
  for (ClearanceMethod value : kClearanceMethods)
    clearance_method.value(to_string(value), value,
                           value == ClearanceMethod::Penalty ? "the running penalty of clearance_weight"
                                                             : "the constraint, by an augmented Lagrangian (default)");

  nb::enum_<WeightScaling> scaling(m, "WeightScaling", "How the task's design weights are read (design.weights).");
  for (WeightScaling value : kWeightScalings)
    scaling.value(to_string(value), value,
                  value == WeightScaling::FingerScaled
                      ? "the paper finger's weights, carried over by the finger's inertia, length and time scale "
                        "(default; the paper's task keeps eqs. 53-54 exactly)"
                      : "the weights as given, in SI units");
  nb::enum_<Discretisation> discretisation(m, "Discretisation",
                                           "The contact design's discrete model (design.discretisation).");
  for (Discretisation value : kDiscretisations)
    discretisation.value(to_string(value), value,
                         value == Discretisation::ExplicitEuler ? "A = I + dt F_x, the paper's (TaskConfig.paper())"
                                                                : "the exact zero-order hold, A = e^(F dt) (default)");
  nb::enum_<TorqueReference> torque_ref(
      m, "TorqueReference", "What the contact design's torque weight r2 weights (contact_phase.torque_reference).");
  for (TorqueReference value : kTorqueReferences)
    torque_ref.value(to_string(value), value,
                     value == TorqueReference::Zero ? "tau itself, as eq. 54 prints (TaskConfig.paper())"
                                                    : "tau - u0, the deviation from the equilibrium torque (default)");
  nb::enum_<StabilityCheck> check(m, "StabilityCheck",
                                  "What a contact design whose loop is unstable on the linear model does.");
  for (StabilityCheck value : kStabilityChecks)
    check.value(to_string(value), value,
                value == StabilityCheck::Warn ? "run it and say so (default)" : "refuse the task (ValueError)");

  nb::class_<TaskConfig>(
      m, "TaskConfig",
      "The tapping task of section IV as data (SI units; the *_deg properties in degrees).\n"
      "TaskConfig.paper() is docs/reference_problem.md's task with the force reference; paper_as_printed() has\n"
      "the printed eq. 54; defaults() is what a task file's missing keys take. Keys: finger_lq.task_schema().")
      .def(nb::init<>())
      .def_static("paper", &TaskConfig::paper, "The reference problem with lambda_ref = 0.1 N (apps/paper.yaml).")
      .def_static("paper_as_printed", &TaskConfig::paper_as_printed, "The printed cost of eq. 54 (no force reference).")
      .def_static("defaults", &TaskConfig::defaults,
                  "The shipped defaults (a task file's missing keys): paper() with the contact design that carries\n"
                  "over to other fingers (contact_discretisation zoh, contact_torque_reference equilibrium).")
      .def("validate", &TaskConfig::validate,
           "Raises finger_lq.InvalidArgument (a ValueError) naming the key of the first bad field (its .field).")
      .def("__repr__", [](const TaskConfig& c) { return repr(c); })
      .def("__copy__", [](const TaskConfig& c) { return TaskConfig(c); })
      .def(
          "__deepcopy__", [](const TaskConfig& c, nb::handle) { return TaskConfig(c); }, nb::arg("memo"))
      .def("to_yaml", &io::write_task_yaml,
           "The config as a task file with every key (what the CLI writes as task.yaml); load_task_yaml reads it back.")
      // Pickling (process pools, Dask workers): the task file, plus the angles in radians as they are,
      // so that the copy is bit-identical (a round trip through degrees could move an ulp).
      .def("__getstate__",
           [](const TaskConfig& c) {
             // An invalid config would pickle but not unpickle (its task file does not load): say so
             // here, where it is made, rather than in a worker process.
             try {
               c.validate();
             } catch (const InvalidArgument& e) {
               throw InvalidArgument(std::string("cannot pickle an invalid TaskConfig: ") + e.what(), e.field());
             }
             return nb::make_tuple(io::write_task_yaml(c), c.theta_start, c.thetadot_start, c.theta0);
           })
      .def("__setstate__",
           [](TaskConfig& c, const std::tuple<std::string, VecX, VecX, VecX>& state) {
             new (&c) TaskConfig(io::load_task_yaml(std::get<0>(state), "<pickled TaskConfig>"));
             c.theta_start = std::get<1>(state);
             c.thetadot_start = std::get<2>(state);
             c.theta0 = std::get<3>(state);
           })
      .def_prop_ro("dof", &TaskConfig::dof, "number of links n")
      .def_rw("chain", &TaskConfig::chain, "the finger's ChainParams")
      .def_rw("surface_normal", &TaskConfig::surface_normal, "surface line normal (2,); Phi = n.p - offset")
      .def_rw("surface_offset", &TaskConfig::surface_offset, "[m]")
      .def_rw("surface_shift", &TaskConfig::surface_shift,
              "[m] the real surface's shift along its normal from the modelled one (only the simulation sees it)")
      .def_prop_rw(
          "contact_model", [](const TaskConfig& c) { return c.contact_model; },
          strict_enum_setter<ContactModel>(&TaskConfig::contact_model, "contact_model"),
          "ContactModel.Bilateral (the paper) or Unilateral")
      .def_rw("restitution", &TaskConfig::restitution, "impact restitution in [0, 1]")
      .def_rw("friction", &TaskConfig::friction,
              "Coulomb friction coefficient mu >= 0 of a point contact (surface.friction); 0 = the frictionless line")
      .def_prop_rw(
          "theta_start_deg", [](const TaskConfig& c) { return VecX(c.theta_start / kDeg); },
          [](TaskConfig& c, const VecX& v) { set_checked_angles(c, &TaskConfig::theta_start, v, "theta_start_deg"); },
          "start posture [deg] (n,)")
      .def_prop_rw(
          "thetadot_start_deg_s", [](const TaskConfig& c) { return VecX(c.thetadot_start / kDeg); },
          [](TaskConfig& c, const VecX& v) {
            set_checked_angles(c, &TaskConfig::thetadot_start, v, "thetadot_start_deg_s");
          },
          "start joint velocities [deg/s] (n,)")
      .def_prop_rw(
          "theta0_deg", [](const TaskConfig& c) { return VecX(c.theta0 / kDeg); },
          [](TaskConfig& c, const VecX& v) { set_checked_angles(c, &TaskConfig::theta0, v, "theta0_deg"); },
          "constrained equilibrium posture [deg] (n,)")
      .def_rw("dt", &TaskConfig::dt, "controller period [s]")
      .def_rw("t_contact", &TaskConfig::t_contact, "planned contact time: the free phase's horizon [s]")
      .def_rw("t_switch", &TaskConfig::t_switch, "switch to the constrained-LQ controller [s]")
      .def_rw("actuator_delay", &TaskConfig::actuator_delay,
              "transport delay of the command [s] (actuator.delay), a whole number of dt; 0 = none (the paper)")
      .def_rw("actuator_time_constant", &TaskConfig::actuator_time_constant,
              "time constant T of the joints' torque lag tau' = (u - tau) / T [s] (actuator.time_constant); 0 = none, "
              "tau = u (the paper); else > dt / 2")
      .def_rw("t_final", &TaskConfig::t_final, "end of the task [s]")
      .def_rw("substeps", &TaskConfig::substeps, "RK4 substeps per controller period")
      .def_prop_rw(
          "free_mode", [](const TaskConfig& c) { return c.free_mode; },
          strict_enum_setter<IlqrMode>(&TaskConfig::free_mode, "free_mode"), "IlqrMode of the free phase")
      .def_rw("free_r", &TaskConfig::free_r, "control weight r of eq. 53")
      .def_rw("free_qf", &TaskConfig::free_qf, "terminal weight of eq. 53")
      .def_rw("free_max_iterations", &TaskConfig::free_max_iterations, "iLQR iteration limit")
      .def_prop_rw(
          "clearance_weight", [](const TaskConfig& c) { return c.free_clearance.weight; },
          [](TaskConfig& c, double v) { c.free_clearance.weight = v; }, "surface-clearance weight [1/(s m^2)]; 0 = off")
      .def_prop_rw(
          "clearance_margin", [](const TaskConfig& c) { return c.free_clearance.margin; },
          [](TaskConfig& c, double v) { c.free_clearance.margin = v; }, "[m]")
      .def_prop_rw(
          "clearance_ramp", [](const TaskConfig& c) { return c.free_clearance.ramp; },
          [](TaskConfig& c, double v) { c.free_clearance.ramp = v; }, "[s]")
      .def_prop_rw(
          "clearance_method", [](const TaskConfig& c) { return c.free_clearance_method; },
          strict_enum_setter<ClearanceMethod>(&TaskConfig::free_clearance_method, "clearance_method"),
          "ClearanceMethod: the constraint by an augmented Lagrangian (default) or the penalty")
      .def_rw("clearance_tolerance", &TaskConfig::free_clearance_tolerance,
              "[m] augmented_lagrangian: the plan may pass the margin by at most this")
      .def_prop_rw(
          "landing_weight", [](const TaskConfig& c) { return c.free_landing.weight; },
          [](TaskConfig& c, double v) { c.free_landing.weight = v; }, "soft-landing weight [s/m^2]; 0 = off")
      .def_prop_rw(
          "landing_band", [](const TaskConfig& c) { return c.free_landing.band; },
          [](TaskConfig& c, double v) { c.free_landing.band = v; }, "soft-landing band [m]")
      .def_rw("replan_every", &TaskConfig::free_replan_every,
              "re-plan the free phase from the measured state every this many control periods (0 = off, the paper)")
      .def_rw("replan_iterations", &TaskConfig::free_replan_iterations,
              "iteration cap of one re-plan, in [1, free_max_iterations]")
      .def_rw("project_theta0", &TaskConfig::project_theta0, "project theta0 onto Phi = 0 before linearising")
      .def_rw("lambda0", &TaskConfig::lambda0, "equilibrium multiplier [N]")
      .def_rw("lambda_ref", &TaskConfig::lambda_ref, "force reference [N]; None = the printed eq. 54")
      .def_prop_rw(
          "force_angle_deg", [](const TaskConfig& c) { return c.force_angle / kDeg; },
          [](TaskConfig& c, double v) { c.force_angle = v * kDeg; },
          "direction of the force from the surface normal [deg] (contact_phase.force_angle_deg); needs friction > 0")
      .def_prop_rw(
          "force_vector_N",
          [](const TaskConfig& c) -> std::optional<std::vector<double>> {
            if (!c.force_vector) return std::nullopt;
            return std::vector<double>{(*c.force_vector)[0], (*c.force_vector)[1]};
          },
          [](TaskConfig& c, const std::optional<std::vector<double>>& v) {
            if (!v) {
              c.force_vector.reset();
              return;
            }
            if (v->size() != 2)
              throw InvalidArgument("TaskConfig: force_vector_N must have size 2 (lambda_n, lambda_t), got " +
                                        std::to_string(v->size()),
                                    "contact_phase.force_vector_N");
            c.set_force_vector(Vec2((*v)[0], (*v)[1]));
          },
          "the force reference as a vector [lambda_n, lambda_t] [N] (contact_phase.force_vector_N); setting it sets "
          "lambda_ref and force_angle_deg to its magnitude and direction; None = lambda_ref at force_angle_deg")
      .def_rw("contact_r1", &TaskConfig::contact_r1, "multiplier weight r1 of eq. 54")
      .def_rw("contact_r2", &TaskConfig::contact_r2, "torque weight r2 of eq. 54")
      .def_rw("contact_qf", &TaskConfig::contact_qf, "terminal weight of eq. 54")
      .def_prop_rw(
          "contact_horizon", [](const TaskConfig& c) { return c.contact_horizon; },
          strict_enum_setter<ContactHorizon>(&TaskConfig::contact_horizon, "contact_horizon"),
          "ContactHorizon of the Theorem 2 design")
      .def_prop_rw(
          "contact_torque_reference", [](const TaskConfig& c) { return c.contact_torque_reference; },
          strict_enum_setter<TorqueReference>(&TaskConfig::contact_torque_reference, "contact_torque_reference"),
          "TorqueReference of the Theorem 2 design's torque weight")
      .def_prop_rw(
          "contact_switch", [](const TaskConfig& c) { return c.contact_switch; },
          strict_enum_setter<ContactSwitch>(&TaskConfig::contact_switch, "contact_switch"),
          "ContactSwitch: the fixed switch at t_switch or the sensed touchdown")
      .def_rw("approach_speed", &TaskConfig::approach_speed,
              "with contact sensing: the normal speed servoed between the switch and the touchdown [m/s]; 0 = off")
      .def_prop_rw(
          "weight_scaling", [](const TaskConfig& c) { return c.weight_scaling; },
          strict_enum_setter<WeightScaling>(&TaskConfig::weight_scaling, "weight_scaling"),
          "WeightScaling of free_r, free_qf, contact_r1, contact_r2, contact_qf")
      .def_prop_rw(
          "contact_discretisation", [](const TaskConfig& c) { return c.contact_discretisation; },
          strict_enum_setter<Discretisation>(&TaskConfig::contact_discretisation, "contact_discretisation"),
          "Discretisation of the Theorem 2 design")
      .def_prop_rw(
          "stability_check", [](const TaskConfig& c) { return c.stability_check; },
          strict_enum_setter<StabilityCheck>(&TaskConfig::stability_check, "stability_check"),
          "StabilityCheck of the contact design")
      .def_rw("success_lambda_tolerance", &TaskConfig::success_lambda_tolerance,
              "the force is held when |lambda(t_final) - lambda target| is at most this [N]")
      .def_prop_rw(
          "success_posture_tolerance_deg", [](const TaskConfig& c) { return c.success_posture_tolerance / kDeg; },
          [](TaskConfig& c, Scalar v) { c.success_posture_tolerance = v * kDeg; },
          "the posture is held when every |theta_i(t_final) - theta0_i| is at most this [deg]");

  m.def(
      "load_task", [](nb::handle path) { return io::load_task_file(path_arg(path, "load_task")); }, nb::arg("path"),
      "Reads a task file (YAML; path: str or os.PathLike such as pathlib.Path) into a validated TaskConfig;\n"
      "finger_lq.InvalidArgument (a ValueError) with file:line:col and the key (its .field).");
  m.def("load_task_yaml", &io::load_task_yaml, nb::arg("text"), nb::arg("source") = "<string>",
        "The same from YAML text.");
  m.def(
      "task_schema",
      [] {
        std::ostringstream os;
        io::write_task_schema(os);
        return os.str();
      },
      "Every task-file key with its unit, default and meaning (a Markdown table, as `finger_lq --schema`).");

  nb::class_<TaskResult>(m, "TaskResult", "What run_task produces: the time series, the iLQR trace, the summary.")
      .def_ro("config", &TaskResult::config)
      .def_ro("columns", &TaskResult::columns, "names of the series columns (SI units in the names)")
      .def_prop_ro(
          "series", [](const TaskResult& r) { return view(r.series); }, nb::rv_policy::reference_internal,
          "(rows, columns) float64, read-only, no copy: phase 0 free / 1 contact, controller 0 iLQR / 1 contact LQ")
      .def(
          "column",
          [](const TaskResult& r, const std::string& name) {
            const Eigen::Index j = column_index(r, name);
            return RoVector(r.series.col(j).data(), {static_cast<size_t>(r.series.rows())}, nb::handle());
          },
          nb::arg("name"), nb::rv_policy::reference_internal, "one series column by name (rows,), no copy")
      .def_ro("trace_columns", &TaskResult::trace_columns)
      .def_prop_ro(
          "ilqr_trace", [](const TaskResult& r) { return view(r.ilqr_trace); }, nb::rv_policy::reference_internal,
          "(iterations, trace_columns) float64, read-only")
      .def_ro("ilqr_cost_history", &TaskResult::ilqr_cost_history)
      .def_prop_ro("ok", &TaskResult::ok, "the iLQR converged and the simulation ended normally")
      .def_prop_ro(
          "summary",
          [](const TaskResult& r) { return nb::module_::import_("json").attr("loads")(io::summary_json(r)); },
          "the summary as a dict: the same content as summary.json (NaN as None)")
      .def("__repr__", [](const TaskResult& r) { return repr(r); })
      .def("to_pandas", &to_pandas,
           "The series as a pandas DataFrame (a copy), one column per name in columns: float64, with the codes\n"
           "step, phase and controller as int64 and pulling as bool. Needs pandas (pip install "
           "'finger_lq[pandas]'):\nImportError saying so where it is not installed.")
      .def("series_csv", &io::series_csv, "series.csv as text (the CLI's bytes)")
      .def("trace_csv", &io::trace_csv, "ilqr_trace.csv as text")
      .def("summary_json", &io::summary_json, "summary.json as text")
      .def("timings_json", &io::timings_json, "timings.json as text: the run's wall-clock times")
      .def_prop_ro(
          "timings",
          [](const TaskResult& r) { return nb::module_::import_("json").attr("loads")(io::timings_json(r)); },
          "timings.json as a dict: the stage times and the iLQR's per-iteration times [s]")
      .def(
          "write",
          [](const TaskResult& r, nb::handle dir) { return io::write_task_outputs(r, path_arg(dir, "write")); },
          nb::arg("dir"),
          "Writes series.csv, ilqr_trace.csv, summary.json, task.yaml and timings.json into dir (str or os.PathLike)\n"
          "as one set (whole or not at all); returns the paths.");

  m.def(
      "run_task",
      [](const TaskConfig& c, std::function<void(const std::string&, double)> progress) {
        // The run works on its own copy, taken while the GIL is held: the caller's TaskConfig may be
        // changed (from the progress callback, or another thread once the GIL is released) while the
        // run goes on; it was validated and then read live, which crashed the interpreter.
        const TaskConfig config = c;
        // The run releases the GIL; a Python progress callback takes it back for each report.
        // Each report also takes Ctrl-C (KeyboardInterrupt) at the stage it reaches: with the GIL
        // released, Python would otherwise see the signal only after the whole run.
        TaskProgress report = [&](const std::string& stage, double f) {
          nb::gil_scoped_acquire acquire;
          if (PyErr_CheckSignals() != 0) throw nb::python_error();
          if (progress) progress(stage, f);
        };
        nb::gil_scoped_release release;
        return run_task(config, report);
      },
      nb::arg("config"), nb::arg("progress") = nb::none(),
      "Runs the task: contact design, free-phase iLQR, hybrid simulation, summary. finger_lq.InvalidArgument\n"
      "(a ValueError) on a bad config;\n"
      "solver trouble is reported in result.summary (and result.ok), not raised.");
}

}  // namespace finger_lq::python
