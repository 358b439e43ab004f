// Task-file loader and writer: one table of known keys drives parsing, the unknown-key check (with a
// did-you-mean), write_task_yaml and the schema printed by `finger_lq --schema`, so they cannot drift apart.
#include "io/task_yaml.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "finger_lq/version.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace finger_lq::io {
namespace {

constexpr Scalar kDeg = M_PI / 180;

std::string where_of(const std::string& source, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return source;
  return source + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& what) {
  throw InvalidArgument("config " + where + ": " + key + ": " + what, key);
}

Scalar as_number(const YAML::Node& node, const std::string& where, const std::string& key) {
  if (!node.IsScalar()) fail(where, key, "expected a number");
  double v;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    fail(where, key, "expected a number, got '" + node.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail(where, key, "expected a finite number, got " + node.Scalar());
  return v;
}

int as_int(const YAML::Node& node, const std::string& where, const std::string& key) {
  const Scalar v = as_number(node, where, key);
  if (v != std::floor(v) || std::abs(v) > 1e9) fail(where, key, "expected a whole number, got " + node.Scalar());
  return static_cast<int>(v);
}

//! `where` without its trailing ":line:col" (the source name), to locate a list element instead.
std::string source_of(const std::string& where) {
  std::size_t end = where.size();
  for (int part = 0; part < 2; ++part) {
    const std::size_t colon = where.rfind(':', end - 1);
    if (colon == std::string::npos || colon + 1 == end || where.find_first_not_of("0123456789", colon + 1) < end)
      return where;
    end = colon;
  }
  return where.substr(0, end);
}

VecX as_vector(const YAML::Node& node, const std::string& where, const std::string& key) {
  if (!node.IsSequence()) fail(where, key, "expected a list of numbers");
  VecX v(static_cast<Eigen::Index>(node.size()));
  for (std::size_t i = 0; i < node.size(); ++i)
    v[static_cast<Eigen::Index>(i)] =
        as_number(node[i], where_of(source_of(where), node[i]), key + "[" + std::to_string(i) + "]");
  return v;
}

Vec2 as_vec2(const YAML::Node& node, const std::string& where, const std::string& key) {
  const VecX v = as_vector(node, where, key);
  if (v.size() != 2) fail(where, key, "expected 2 numbers, got " + std::to_string(v.size()));
  return v;
}

bool as_bool(const YAML::Node& node, const std::string& where, const std::string& key) {
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    fail(where, key, "expected true or false, got '" + (node.IsScalar() ? node.Scalar() : std::string("?")) + "'");
  }
}

std::string as_choice(const YAML::Node& node, const std::string& where, const std::string& key,
                      const std::vector<std::string>& choices) {
  const std::string s = node.IsScalar() ? node.Scalar() : "";
  if (std::find(choices.begin(), choices.end(), s) == choices.end()) {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    fail(where, key, "expected one of " + list + ", got '" + s + "'");
  }
  return s;
}

//! The value of an enum key: one of `all`'s names (to_string's, in the table's order, the default first).
template <class E, std::size_t N>
E as_enum(const YAML::Node& node, const std::string& where, const std::string& key, const E (&all)[N]) {
  std::vector<std::string> names;
  for (E e : all) names.push_back(to_string(e));
  const std::string name = as_choice(node, where, key, names);
  for (E e : all)
    if (name == to_string(e)) return e;
  return all[0];  // not reached: as_choice took one of the names
}

//! The shortest decimal that reads back as exactly `v` (at most 17 significant digits), or, with a
//! scale (degrees), the shortest whose value times the scale is exactly v: 60 deg, not 59.999999999999993.
std::string shortest(Scalar v, Scalar scale = 1) {
  char buf[64];
  const Scalar x = v / scale;
  const Scalar mag = std::abs(x);
  for (int digits = 1; digits <= 17; ++digits) {
    if (mag >= 1e-4 && mag < 1e16) {  // plain notation (60, not 6e+01), with `digits` significant digits
      const int decimals = std::max(0, digits - 1 - static_cast<int>(std::floor(std::log10(mag))));
      std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
    } else {
      std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    }
    if ((scale == 1 ? std::strtod(buf, nullptr) : std::strtod(buf, nullptr) * scale) == v) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", v / scale);  // no decimal reproduces v through the scale
  return buf;
}

std::string num17(Scalar v) { return shortest(v); }

std::string list17(const VecX& v, Scalar scale = 1) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? ", " : "") + shortest(v[i], scale);
  return out + "]";
}

//! Reads the node into the config; `key` is "section.name", for the messages.
using Read = std::function<void(const YAML::Node&, const std::string& where, const std::string& key, TaskConfig&)>;
//! The key's value as task-file text; nullopt: the key is left out (model.n for the paper preset).
using Write = std::function<std::optional<std::string>(const TaskConfig&)>;

//! One key of the task file: where it lives, its unit and meaning, how it is read and how it is
//! written. `default_text` (the schema's default column) is `write(TaskConfig::defaults())` unless the
//! entry gives one, which it does only where that task's written value is not the default a user
//! sees (a key the paper task leaves out, or one that follows another key).
struct Key {
  std::string section, name, unit, doc;
  Read read;
  Write write;
  std::string default_text;  //!< given only for the exceptions; empty: filled in from the writer below
  Key(std::string section_, std::string name_, std::string unit_, std::string doc_, Read read_, Write write_,
      std::string default_text_ = "")
      : section(std::move(section_)),
        name(std::move(name_)),
        unit(std::move(unit_)),
        doc(std::move(doc_)),
        read(std::move(read_)),
        write(std::move(write_)),
        default_text(std::move(default_text_)) {}
};

//! An enum key (unit "-"): read with as_enum over `all`, written with to_string, into `field`.
template <class E, std::size_t N>
Key enum_key(std::string section, std::string name, std::string doc, E TaskConfig::*field, const E (&all)[N]) {
  return Key(
      std::move(section), std::move(name), "-", std::move(doc),
      [field, &all](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
        c.*field = as_enum(n, w, key, all);
      },
      [field](const TaskConfig& c) { return std::string(to_string(c.*field)); });
}

const std::vector<Key>& schema() {
  static const std::vector<Key> keys = [] {
    std::vector<Key> k;
    // model
    k.push_back(
        {"model", "preset", "-",
         "paper (docs/reference_problem.md: 3 links, point masses) or uniform (n equal links, 0.17 m, 0.13 kg in all)",
         [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
           c.model_preset =
               as_choice(n, w, key, std::vector<std::string>(std::begin(kModelPresets), std::end(kModelPresets)));
           c.chain = c.model_preset == kModelPresetPaper ? ChainParams::paper() : ChainParams::uniform(3);
         },
         [](const TaskConfig& c) { return c.model_preset; }});
    // Not write(paper()): the paper preset leaves model.n out (its links are given one by one); 3 is
    // the number of links model.preset: uniform takes without it (ChainParams::uniform(3) above).
    k.push_back({"model", "n", "-", "number of links (with preset: uniform)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   if (c.model_preset != kModelPresetUniform)
                     fail(w, key, std::string("is only for model.preset: ") + kModelPresetUniform);
                   const int links = as_int(n, w, key);
                   if (links < 1 || links > 64) fail(w, key, "expected 1 to 64 links, got " + std::to_string(links));
                   c.chain = ChainParams::uniform(links);
                 },
                 [](const TaskConfig& c) -> std::optional<std::string> {
                   if (c.model_preset != kModelPresetUniform) return std::nullopt;
                   return std::to_string(c.chain.lengths.size());
                 },
                 "3"});
    k.push_back({"model", "lengths", "m", "link lengths (n), > 0",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.chain.lengths = as_vector(n, w, key);
                   c.chain.com_offsets = c.chain.lengths;  // point masses unless com_offsets is given
                 },
                 [](const TaskConfig& c) { return list17(c.chain.lengths); }});
    k.push_back({"model", "masses", "kg", "link masses (n), > 0",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.chain.masses = as_vector(n, w, key);
                 },
                 [](const TaskConfig& c) { return list17(c.chain.masses); }});
    // Not write(paper()) (which is the paper's lengths): without the key the offsets follow whatever
    // model.lengths is, as its reader does.
    k.push_back({"model", "com_offsets", "m", "centre of mass of each link from its proximal joint (n), in [0, length]",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.chain.com_offsets = as_vector(n, w, key);
                 },
                 [](const TaskConfig& c) { return list17(c.chain.com_offsets); }, "= lengths"});
    k.push_back({"model", "inertias", "kg m^2", "rotational inertia of each link about its centre of mass (n), >= 0",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.chain.inertias = as_vector(n, w, key);
                 },
                 [](const TaskConfig& c) { return list17(c.chain.inertias); }});
    k.push_back({"model", "gravity", "m/s^2", "gravity in the plane of motion (the paper: horizontal plane, zero)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.chain.gravity = as_vec2(n, w, key);
                 },
                 [](const TaskConfig& c) { return list17(c.chain.gravity); }});
    // surface
    k.push_back({"surface", "normal", "-",
                 "surface line normal, pointing out of the free side (normalised); Phi = normal . p - offset",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.surface_normal = as_vec2(n, w, key);
                 },
                 [](const TaskConfig& c) { return list17(c.surface_normal); }});
    k.push_back({"surface", "offset", "m", "surface line offset (the paper's surface is x = 0)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.surface_offset = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.surface_offset); }});
    k.push_back({"surface", "shift", "m",
                 "surface uncertainty: the real surface lies this far along the normal from the modelled one (only the "
                 "simulation sees it)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.surface_shift = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.surface_shift); }});
    k.push_back(enum_key("surface", "contact",
                         "bilateral (the paper) or unilateral (pulling, lambda < 0, lifts the fingertip off)",
                         &TaskConfig::contact_model, kContactModels));
    k.push_back({"surface", "restitution", "-", "impact restitution coefficient in [0, 1] (0: plastic)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.restitution = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.restitution); }});
    k.push_back({"surface", "friction", "-",
                 "Coulomb friction coefficient mu >= 0 of a point contact: 0 = the frictionless line (the paper); > 0 "
                 "the fingertip sticks where it touches while abs(lambda_t) <= mu lambda_n, else slides (impacts plastic: "
                 "surface.restitution is not used)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.friction = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.friction); }});
    // actuator
    k.push_back({"actuator", "delay", "s",
                 "transport delay of the command (the neural path), a whole number of timing.dt steps: the command of "
                 "step k acts at step k + delay / dt; 0 = none (the paper)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.actuator_delay = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.actuator_delay); }});
    k.push_back({"actuator", "time_constant", "s",
                 "time constant T of the first-order lag of each joint's torque on its command, tau' = (u - tau) / T; "
                 "the controllers then act on (theta, thetadot, tau); 0 = none, tau = u (the paper); else > timing.dt / 2",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.actuator_time_constant = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.actuator_time_constant); }});
    // start
    k.push_back({"start", "theta_deg", "deg",
                 "start posture (n), at rest unless thetadot_deg_s is given; must be on the free side",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.theta_start = as_vector(n, w, key) * kDeg;
                 },
                 [](const TaskConfig& c) { return list17(c.theta_start, kDeg); }});
    k.push_back({"start", "thetadot_deg_s", "deg/s", "start joint velocities (n); not given: at rest, for any n",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.thetadot_start = as_vector(n, w, key) * kDeg;
                 },
                 [](const TaskConfig& c) { return list17(c.thetadot_start, kDeg); }});
    // timing
    k.push_back({"timing", "dt", "s", "controller period and discretisation step (eqs. 8, 19)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.dt = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.dt); }});
    k.push_back({"timing", "t_contact", "s", "planned contact time: the free phase's horizon (eq. 53)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.t_contact = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.t_contact); }});
    k.push_back({"timing", "t_switch", "s", "switch from the iLQR to the constrained-LQ controller, in [0, t_contact]",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.t_switch = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.t_switch); }});
    k.push_back({"timing", "t_final", "s", "end of the task",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.t_final = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.t_final); }});
    k.push_back({"timing", "substeps", "-", "RK4 substeps per controller period in the simulation",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.substeps = as_int(n, w, key);
                 },
                 [](const TaskConfig& c) { return std::to_string(c.substeps); }});
    // free phase
    k.push_back(enum_key(
        "free_phase", "mode",
        "iLQR algorithm: robust (line search, regularisation), paper (Theorem 1 as printed) or ddp (second order)",
        &TaskConfig::free_mode, kIlqrModes));
    k.push_back({"free_phase", "r", "1/(N m)^2", "control weight r of eq. 53: running cost 1/2 dt r tau^T tau",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_r = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_r); }});
    k.push_back({"free_phase", "qf", "-", "terminal weight: Qf = qf I (eq. 53)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_qf = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_qf); }});
    k.push_back({"free_phase", "max_iterations", "-", "iLQR iteration limit",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_max_iterations = as_int(n, w, key);
                 },
                 [](const TaskConfig& c) { return std::to_string(c.free_max_iterations); }});
    k.push_back({"free_phase", "clearance_weight", "1/(s m^2)",
                 "not in the paper: > 0 keeps the planned swing off the surface (0 = off: eq. 53 alone, whose optimum "
                 "passes through it); with clearance_method penalty, the w of the running penalty 1/2 dt w "
                 "max(0, Phi + margin)^2",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_clearance.weight = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_clearance.weight); }});
    k.push_back({"free_phase", "clearance_margin", "m", "distance the clearance keeps from the surface",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_clearance.margin = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_clearance.margin); }});
    k.push_back({"free_phase", "clearance_ramp", "s",
                 "the margin shrinks linearly to 0 over this last part of the free phase, so the target on the surface "
                 "stays reachable",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_clearance.ramp = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_clearance.ramp); }});
    k.push_back(enum_key("free_phase", "clearance_method",
                         "not in the paper: augmented_lagrangian (the constraint Phi + margin <= 0, held to "
                         "clearance_tolerance by multipliers; clearance_weight > 0 only turns it on) or penalty (the "
                         "running penalty of clearance_weight)",
                         &TaskConfig::free_clearance_method, kClearanceMethods));
    k.push_back({"free_phase", "clearance_tolerance", "m",
                 "augmented_lagrangian: the plan may pass the margin by at most this",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_clearance_tolerance = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_clearance_tolerance); }});
    k.push_back({"free_phase", "landing_weight", "s/m^2",
                 "not in the paper: soft landing, running term 1/2 dt w sigma(Phi) max(0, Phidot)^2 on the fingertip's "
                 "speed towards the surface, sigma 1 within landing_band of it, fading to 0 at twice that (0 = off)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_landing.weight = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_landing.weight); }});
    k.push_back({"free_phase", "landing_band", "m", "distance from the surface within which the soft landing acts",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_landing.band = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.free_landing.band); }});
    k.push_back({"free_phase", "replan_every", "-",
                 "not in the paper: receding-horizon re-planning, the free phase's iLQR re-solved from the measured "
                 "state every this many control periods towards the modelled contact at t_contact (0 = off)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_replan_every = as_int(n, w, key);
                 },
                 [](const TaskConfig& c) { return std::to_string(c.free_replan_every); }});
    k.push_back({"free_phase", "replan_iterations", "-",
                 "iteration cap of one re-plan (real-time iteration), in [1, max_iterations]",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.free_replan_iterations = as_int(n, w, key);
                 },
                 [](const TaskConfig& c) { return std::to_string(c.free_replan_iterations); }});
    // contact phase
    k.push_back({"contact_phase", "theta0_deg", "deg",
                 "constrained equilibrium posture (n); the paper prints 37 for the last",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.theta0 = as_vector(n, w, key) * kDeg;
                 },
                 [](const TaskConfig& c) { return list17(c.theta0, kDeg); }});
    k.push_back({"contact_phase", "project_theta0", "-", "project theta0 onto the surface (Phi = 0) before linearising",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.project_theta0 = as_bool(n, w, key);
                 },
                 [](const TaskConfig& c) { return std::string(c.project_theta0 ? "true" : "false"); }});
    k.push_back({"contact_phase", "lambda0", "N",
                 "equilibrium multiplier: the force the controller is linearised about",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.lambda0 = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.lambda0); }});
    k.push_back({"contact_phase", "lambda_ref", "N",
                 "force reference in the cost 1/2 dt r1 (lambda - lambda_ref)^2; null = the printed eq. 54",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   if (n.IsNull())
                     c.lambda_ref.reset();
                   else
                     c.lambda_ref = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return c.lambda_ref ? num17(*c.lambda_ref) : std::string("null"); }});
    k.push_back({"contact_phase", "force_angle_deg", "deg",
                 "direction of the force (lambda0, lambda_ref as magnitudes) from the surface normal, towards the "
                 "tangent (the normal turned by +90 deg), in (-90, 90); not 0 needs surface.friction > 0",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.force_angle = as_number(n, w, key) * kDeg;
                 },
                 [](const TaskConfig& c) { return shortest(c.force_angle, kDeg); }});
    k.push_back({"contact_phase", "force_vector_N", "N",
                 "the force reference as a vector [lambda_n, lambda_t] in the surface's frame (lambda_n > 0); sets "
                 "lambda_ref and force_angle_deg, which given alongside must agree with it; null = lambda_ref at "
                 "force_angle_deg",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   if (n.IsNull())
                     c.force_vector.reset();
                   else
                     c.force_vector = as_vec2(n, w, key);
                 },
                 [](const TaskConfig& c) { return c.force_vector ? list17(*c.force_vector) : std::string("null"); }});
    k.push_back({"contact_phase", "r1", "1/N^2", "multiplier weight r1 of eq. 54",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.contact_r1 = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.contact_r1); }});
    k.push_back({"contact_phase", "r2", "1/(N m)^2", "torque weight r2 of eq. 54",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.contact_r2 = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.contact_r2); }});
    k.push_back({"contact_phase", "qf", "-", "terminal weight: Qf = qf I (eq. 54)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.contact_qf = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.contact_qf); }});
    k.push_back(
        enum_key("contact_phase", "horizon",
                 "design window of Theorem 2: switch_to_end (t_switch..t_final) or paper_window (t_contact..t_final)",
                 &TaskConfig::contact_horizon, kContactHorizons));
    k.push_back(
        enum_key("contact_phase", "torque_reference",
                 "what r2 weights: equilibrium (tau - u0, not the paper: the regulator keeps the force-production torque "
                 "u0 instead of shedding part of it) or zero (tau itself, eq. 54 as printed; apps/paper.yaml)",
                 &TaskConfig::contact_torque_reference, kTorqueReferences));
    k.push_back(enum_key("contact_phase", "switch",
                         "when the contact controller takes over: time (at timing.t_switch, the paper) or "
                         "touchdown_or_time (at a sensed touchdown if before t_switch; the controller's equilibrium then "
                         "moves to the surface where the fingertip touched; frictionless line only)",
                         &TaskConfig::contact_switch, kContactSwitches));
    k.push_back({"contact_phase", "approach_speed", "m/s",
                 "with switch: touchdown_or_time, between a switch before touchdown and the touchdown the fingertip's "
                 "normal speed is servoed to this instead of pushed by u0 (0 = off: u0 pushes)",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.approach_speed = as_number(n, w, key);
                 },
                 [](const TaskConfig& c) { return num17(c.approach_speed); }});
    // design: how both designs read their weights, the contact design's discrete model and its stability check
    k.push_back(
        enum_key("design", "weights",
                 "finger_scaled: free_phase.r, qf and contact_phase.r1, r2, qf are the paper finger's and are carried "
                 "over to this finger by its inertia, length and time scale (r, r2 x rT^3/rI^2, r1 x rL rT/rI, the "
                 "rate part of qf x rT^2; all ratios 1 for the paper's task); absolute: used as given",
                 &TaskConfig::weight_scaling, kWeightScalings));
    k.push_back(
        enum_key("design", "discretisation",
                 "the contact design's discrete model (eqs. 20-21): zoh (the exact zero-order hold, e^(F dt)) or euler "
                 "(the paper: A = I + dt F_x; apps/paper.yaml)",
                 &TaskConfig::contact_discretisation, kDiscretisations));
    k.push_back(
        enum_key("design", "stability_check",
                 "a contact design whose closed loop has spectral radius >= 1 on the exact linear model: warn (run it, "
                 "summary.json loop_stable false) or error (refuse the task)",
                 &TaskConfig::stability_check, kStabilityChecks));
    // success: the verdict on the tap (summary.json "outcome", the CLI's exit status 3)
    k.push_back(
        {"success", "lambda_tolerance", "N",
         "the force is held when lambda at t_final is within this of lambda_ref (of lambda0 without a lambda_ref)",
         [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
           c.success_lambda_tolerance = as_number(n, w, key);
         },
         [](const TaskConfig& c) { return num17(c.success_lambda_tolerance); }});
    k.push_back({"success", "posture_tolerance_deg", "deg",
                 "the posture is held when every joint ends within this of theta0",
                 [](const YAML::Node& n, const std::string& w, const std::string& key, TaskConfig& c) {
                   c.success_posture_tolerance = as_number(n, w, key) * kDeg;
                 },
                 [](const TaskConfig& c) { return shortest(c.success_posture_tolerance, kDeg); }});
    // The default column: what the writer gives for the shipped defaults, unless the entry says otherwise.
    const TaskConfig paper = TaskConfig::defaults();
    for (Key& key : k) {
      if (!key.default_text.empty()) continue;
      const std::optional<std::string> text = key.write(paper);
      if (!text) throw std::logic_error("task schema: " + key.section + "." + key.name + " has no default text");
      key.default_text = *text;
    }
    return k;
  }();
  return keys;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string did_you_mean(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(3, key.size() / 3) + 1;
  for (const auto& k : known) {
    const std::size_t d = edit_distance(key, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

//! Where each document of a YAML text starts (the event parser's handler; nothing else is kept).
struct DocumentCounter : YAML::EventHandler {
  YAML::Mark last;
  void OnDocumentStart(const YAML::Mark& mark) override { last = mark; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

//! YAML that other readers take differently is refused: a key given twice (yaml-cpp keeps the first,
//! PyYAML the last) and an explicit tag (`!!str 5`, `!custom x`: the loader would ignore it).
//! `budget` bounds the nodes visited: aliases share nodes, so a small "billion laughs" document
//! expands exponentially; a task file has a few hundred nodes.
//! `depth` bounds the recursion (the fuzzer overflowed the stack with ~2000 nested brackets); a task
//! file is three levels deep.
void reject_tags_and_duplicates(const YAML::Node& node, const std::string& source, long& budget,
                                const std::string& path = "task", int depth = 0) {
  if (--budget < 0)
    fail(where_of(source, node), path,
         "the document expands to more than 100000 nodes (aliases?); a task file has a few hundred");
  if (depth > 32) fail(where_of(source, node), path, "nested deeper than 32 levels; a task file has three");
  const std::string& tag = node.Tag();
  if (!tag.empty() && tag != "?" && tag != "!")
    fail(where_of(source, node), path, "explicit YAML tags are not supported, got '" + tag + "'");
  if (node.IsMap()) {
    std::vector<std::string> seen;
    for (const auto& entry : node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string();
      const std::string where = path == "task" ? key : path + "." + key;
      if (entry.first.IsScalar()) {
        if (std::find(seen.begin(), seen.end(), key) != seen.end())
          fail(where_of(source, entry.first), where, "given twice (each key may appear once)");
        seen.push_back(key);
      }
      reject_tags_and_duplicates(entry.first, source, budget, where, depth + 1);
      reject_tags_and_duplicates(entry.second, source, budget, where, depth + 1);
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) reject_tags_and_duplicates(item, source, budget, path, depth + 1);
  }
}

TaskConfig parse(const YAML::Node& root, const std::string& source) {
  TaskConfig cfg = TaskConfig::defaults();
  if (root.IsNull()) {
    cfg.validate();
    return cfg;
  }
  if (!root.IsMap())
    fail(where_of(source, root), "task", "expected a mapping of sections (model, surface, start, ...)");
  const auto& keys = schema();
  std::vector<std::string> sections;
  for (const auto& k : keys)
    if (std::find(sections.begin(), sections.end(), k.section) == sections.end()) sections.push_back(k.section);
  // Sections in schema order, so that e.g. model.n is applied before model.lengths.
  // Keys must be plain names: YAML allows a list or a map as a key ("? [a, b]: 1"), and as<string>()
  // on one throws yaml-cpp's own exception type (found by the fuzzer).
  const auto key_name = [&](const YAML::Node& key) {
    if (!key.IsScalar()) fail(where_of(source, key), "task", "expected a key name, got a list or a mapping as a key");
    return key.Scalar();
  };
  for (const auto& entry : root) {
    const std::string name = key_name(entry.first);
    if (std::find(sections.begin(), sections.end(), name) == sections.end())
      fail(where_of(source, entry.first), name, "unknown section" + did_you_mean(name, sections));
    if (!entry.second.IsMap() && !entry.second.IsNull())
      fail(where_of(source, entry.second), name, "expected a mapping of keys");
    std::vector<std::string> known;
    for (const auto& k : keys)
      if (k.section == name) known.push_back(k.name);
    for (const auto& item : entry.second) {
      const std::string key = key_name(item.first);
      if (std::find(known.begin(), known.end(), key) == known.end())
        fail(where_of(source, item.first), name + "." + key, "unknown key" + did_you_mean(key, known));
    }
  }
  for (const auto& k : keys) {
    const YAML::Node sec = root[k.section];
    if (!sec || !sec.IsMap()) continue;
    const YAML::Node node = sec[k.name];
    if (!node) continue;
    try {
      k.read(node, where_of(source, node), k.section + "." + k.name, cfg);
    } catch (const InvalidArgument&) {
      throw;
    } catch (const std::exception& e) {
      fail(where_of(source, node), k.section + "." + k.name, e.what());
    }
  }
  // At rest unless start.thetadot_deg_s is given, for any n (the default was the paper's 3 zeros).
  const YAML::Node start = root["start"];
  if (!(start && start.IsMap() && start["thetadot_deg_s"])) cfg.thetadot_start = VecX::Zero(cfg.chain.dof());
  // contact_phase.force_vector_N sets the magnitude and the angle that the file does not give; those it gives must
  // agree with it (validate()) and are kept as written, so that the file reads back to the same bits.
  if (const std::optional<Vec2> force_vector = cfg.force_vector) {
    const YAML::Node contact = root["contact_phase"];
    const auto given = [&](const char* key) { return contact && contact.IsMap() && contact[key]; };
    TaskConfig from_vector = cfg;
    from_vector.set_force_vector(*force_vector);
    if (!given("lambda_ref")) cfg.lambda_ref = from_vector.lambda_ref;
    if (!given("force_angle_deg")) cfg.force_angle = from_vector.force_angle;
  }
  // With preset uniform and n given, the paper's 3-joint postures no longer fit: say so by key.
  try {
    cfg.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("config " + source + ": " + e.what(), e.field());
  }
  return cfg;
}

}  // namespace

namespace {

//! An error message as one line of valid UTF-8: a message quotes pieces of the input (a key, a value,
//! yaml-cpp's "unknown escape character: <one byte of a multi-byte character>"), and Python could not
//! decode a cut UTF-8 sequence (UnicodeDecodeError instead of ValueError, found by the hypothesis
//! tests) nor could the CLI keep a message with a newline on one line. Invalid bytes and control
//! characters become \xNN.
std::string one_clean_line(const std::string& s) {
  std::string out;
  char hex[8];
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    bool ok = len > 0 && i + len <= s.size();
    for (std::size_t k = 1; ok && k < len; ++k) ok = (static_cast<unsigned char>(s[i + k]) >> 6) == 0x2;
    if (ok && len == 1 && (c < 0x20 || c == 0x7F)) ok = false;
    if (ok) {
      out.append(s, i, len);
      i += len;
    } else {
      std::snprintf(hex, sizeof hex, "\\x%02X", c);
      out += hex;
      ++i;
    }
  }
  return out;
}

TaskConfig load_task_yaml_unclean(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    // One document: a second one was ignored silently. Counted with the event parser, stopping at the
    // second: yaml-cpp's LoadAll never ends on some malformed input ("," yields document after
    // document until memory runs out; the hypothesis tests found it).
    {
      std::istringstream in(text);
      YAML::Parser parser(in);
      DocumentCounter counter;
      int docs = 0;
      while (docs < 2 && parser.HandleNextDocument(counter)) ++docs;
      if (docs > 1)
        fail(source + ":" + std::to_string(counter.last.line + 1) + ":" + std::to_string(counter.last.column + 1),
             "task", "expected one YAML document, got more (a second '---' starts another)");
    }
    root = YAML::Load(text);
    long budget = 100000;
    reject_tags_and_duplicates(root, source, budget);
  } catch (const YAML::ParserException& e) {
    throw InvalidArgument("config " + source + ":" + std::to_string(e.mark.line + 1) + ":" +
                          std::to_string(e.mark.column + 1) + ": malformed YAML: " + e.msg);
  }
  try {
    return parse(root, source);
  } catch (const YAML::Exception& e) {
    // Every yaml-cpp error the checks above do not anticipate still leaves as the documented type.
    throw InvalidArgument("config " + source + ":" + std::to_string(e.mark.line + 1) + ":" +
                          std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

}  // namespace

//! A message quotes the user's input (a value, a key): a 10 MB bad value was echoed whole. The
//! first and last 240 characters say where and what; the middle is counted, not shown.
std::string bounded(const std::string& s) {
  constexpr std::size_t keep = 240;
  if (s.size() <= 2 * keep + 64) return s;
  std::size_t head = keep, tail = s.size() - keep;
  while (head > 0 && (static_cast<unsigned char>(s[head]) & 0xC0) == 0x80) --head;  // whole UTF-8 characters
  while (tail < s.size() && (static_cast<unsigned char>(s[tail]) & 0xC0) == 0x80) ++tail;
  return s.substr(0, head) + " [... " + std::to_string(tail - head) + " bytes ...] " + s.substr(tail);
}

TaskConfig load_task_yaml(const std::string& text, const std::string& source) {
  try {
    return load_task_yaml_unclean(text, source);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(bounded(one_clean_line(e.what())), bounded(one_clean_line(e.field())));
  }
}

TaskConfig load_task_file(const std::string& path) {
  // A task file is a small regular file. Opened without blocking (a FIFO would wait for a writer
  // forever), checked to be regular (a directory read as an empty file ran the default task;
  // /dev/zero was read until memory ran out), bounded in size, and every read checked.
  const std::string shown = "'" + one_clean_line(path) + "'";
  if (path.find('\0') != std::string::npos) throw InvalidArgument("config: the path " + shown + " contains a NUL byte");
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw InvalidArgument("config: cannot read file " + shown + ": " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InvalidArgument("config: cannot stat " + shown + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw InvalidArgument("config: " + shown + " is not a regular file (" +
                          (S_ISDIR(st.st_mode)                          ? "a directory"
                           : S_ISFIFO(st.st_mode)                       ? "a FIFO"
                           : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                                                                        : "not a file") +
                          ")");
  if (st.st_size > kMaxTaskFileBytes)
    throw InvalidArgument("config: " + shown + " is " + std::to_string(st.st_size) +
                          " bytes; a task file may have at most " + std::to_string(kMaxTaskFileBytes));
  std::string text;
  char buf[8192];
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw InvalidArgument("config: cannot read " + shown + ": " + std::strerror(errno));
    }
    if (got == 0) break;
    text.append(buf, static_cast<std::size_t>(got));
    if (text.size() > static_cast<std::size_t>(kMaxTaskFileBytes))  // it grew while being read
      throw InvalidArgument("config: " + shown + " has more than " + std::to_string(kMaxTaskFileBytes) +
                            " bytes; a task file may have at most that");
  }
  return load_task_yaml(text, one_clean_line(path));
}

std::string write_task_yaml(const TaskConfig& config) {
  std::string out = "# finger_lq " + std::string(version) + " task file: every key of the schema, as run\n";
  std::string section;
  for (const auto& k : schema()) {
    const std::optional<std::string> value = k.write(config);
    if (!value) continue;
    if (k.section != section) {
      section = k.section;
      out += section + ":\n";
    }
    out += "  " + k.name + ": " + *value + "\n";
  }
  return out;
}

void write_task_schema(std::ostream& os) {
  os << "| key | unit | default | meaning |\n|---|---|---|---|\n";
  for (const auto& k : schema())
    os << "| `" << k.section << "." << k.name << "` | " << k.unit << " | " << k.default_text << " | " << k.doc
       << " |\n";
}

}  // namespace finger_lq::io
