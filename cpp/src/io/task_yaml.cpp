// Task-file loader: a table of known keys drives parsing, the unknown-key check (with a
// did-you-mean) and the schema printed by `finger_lq --schema`, so the three cannot drift apart.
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
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace finger_lq::io {
namespace {

constexpr Scalar kDeg = M_PI / 180;

//! One key of the schema. `apply` reads the node into the config; `doc` says unit and meaning.
struct Key {
  std::string section, name, unit, default_text, doc;
  std::function<void(const YAML::Node&, const std::string& where, TaskConfig&)> apply;
};

std::string where_of(const std::string& source, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return source;
  return source + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& what) {
  throw InvalidArgument("config " + where + ": " + key + ": " + what);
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

std::string fmt_vec(const VecX& v, Scalar scale = 1) {
  std::ostringstream os;
  os << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    os << (i ? ", " : "") << detail::fmt(std::round(v[i] / scale * 1e4) / 1e4);
  os << "]";
  return os.str();
}

std::string shortest(Scalar v, Scalar scale = 1);

const std::vector<Key>& schema() {
  static const std::vector<Key> keys = [] {
    const TaskConfig d = TaskConfig::paper();
    std::vector<Key> k;
    // model
    k.push_back(
        {"model", "preset", "-", "paper",
         "paper (docs/reference_problem.md: 3 links, point masses) or uniform (n equal links, 0.17 m, 0.13 kg in all)",
         [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
           c.model_preset = as_choice(n, w, "model.preset", {"paper", "uniform"});
           c.chain = c.model_preset == "paper" ? ChainParams::paper() : ChainParams::uniform(3);
         }});
    k.push_back({"model", "n", "-", "3", "number of links (with preset: uniform)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   if (c.model_preset != "uniform") fail(w, "model.n", "is only for model.preset: uniform");
                   const int links = as_int(n, w, "model.n");
                   if (links < 1 || links > 64)
                     fail(w, "model.n", "expected 1 to 64 links, got " + std::to_string(links));
                   c.chain = ChainParams::uniform(links);
                 }});
    k.push_back({"model", "lengths", "m", fmt_vec(d.chain.lengths), "link lengths (n), > 0",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.chain.lengths = as_vector(n, w, "model.lengths");
                   c.chain.com_offsets = c.chain.lengths;  // point masses unless com_offsets is given
                 }});
    k.push_back({"model", "masses", "kg", fmt_vec(d.chain.masses), "link masses (n), > 0",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.chain.masses = as_vector(n, w, "model.masses");
                 }});
    k.push_back({"model", "com_offsets", "m", "= lengths",
                 "centre of mass of each link from its proximal joint (n), in [0, length]",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.chain.com_offsets = as_vector(n, w, "model.com_offsets");
                 }});
    k.push_back({"model", "inertias", "kg m^2", "[0, 0, 0]",
                 "rotational inertia of each link about its centre of mass (n), >= 0",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.chain.inertias = as_vector(n, w, "model.inertias");
                 }});
    k.push_back({"model", "gravity", "m/s^2", "[0, 0]",
                 "gravity in the plane of motion (the paper: horizontal plane, zero)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.chain.gravity = as_vec2(n, w, "model.gravity");
                 }});
    // surface
    k.push_back({"surface", "normal", "-", "[1, 0]",
                 "surface line normal, pointing out of the free side (normalised); Phi = normal . p - offset",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.surface_normal = as_vec2(n, w, "surface.normal");
                 }});
    k.push_back({"surface", "offset", "m", "0", "surface line offset (the paper's surface is x = 0)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.surface_offset = as_number(n, w, "surface.offset");
                 }});
    k.push_back({"surface", "shift", "m", "0",
                 "surface uncertainty: the real surface lies this far along the normal from the modelled one (only the "
                 "simulation sees it)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.surface_shift = as_number(n, w, "surface.shift");
                 }});
    k.push_back({"surface", "contact", "-", "bilateral",
                 "bilateral (the paper) or unilateral (pulling, lambda < 0, lifts the fingertip off)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.contact_model = as_choice(n, w, "surface.contact", {"bilateral", "unilateral"}) == "bilateral"
                                         ? ContactModel::Bilateral
                                         : ContactModel::Unilateral;
                 }});
    k.push_back({"surface", "restitution", "-", "0", "impact restitution coefficient in [0, 1] (0: plastic)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.restitution = as_number(n, w, "surface.restitution");
                 }});
    // start
    k.push_back({"start", "theta_deg", "deg", fmt_vec(d.theta_start, kDeg),
                 "start posture (n), at rest unless thetadot_deg_s is given; must be on the free side",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.theta_start = as_vector(n, w, "start.theta_deg") * kDeg;
                 }});
    k.push_back({"start", "thetadot_deg_s", "deg/s", "[0, 0, 0]",
                 "start joint velocities (n); not given: at rest, for any n",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.thetadot_start = as_vector(n, w, "start.thetadot_deg_s") * kDeg;
                 }});
    // timing
    k.push_back(
        {"timing", "dt", "s", "0.001", "controller period and discretisation step (eqs. 8, 19)",
         [](const YAML::Node& n, const std::string& w, TaskConfig& c) { c.dt = as_number(n, w, "timing.dt"); }});
    k.push_back({"timing", "t_contact", "s", "0.5", "planned contact time: the free phase's horizon (eq. 53)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.t_contact = as_number(n, w, "timing.t_contact");
                 }});
    k.push_back({"timing", "t_switch", "s", "0.35",
                 "switch from the iLQR to the constrained-LQ controller, in [0, t_contact]",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.t_switch = as_number(n, w, "timing.t_switch");
                 }});
    k.push_back({"timing", "t_final", "s", "0.6", "end of the task",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.t_final = as_number(n, w, "timing.t_final");
                 }});
    k.push_back({"timing", "substeps", "-", "10", "RK4 substeps per controller period in the simulation",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.substeps = as_int(n, w, "timing.substeps");
                 }});
    // free phase
    k.push_back(
        {"free_phase", "mode", "-", "robust",
         "iLQR algorithm: robust (line search, regularisation), paper (Theorem 1 as printed) or ddp (second order)",
         [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
           std::vector<std::string> names;
           for (IlqrMode mode : kIlqrModes) names.push_back(to_string(mode));
           const std::string name = as_choice(n, w, "free_phase.mode", names);
           for (IlqrMode mode : kIlqrModes)
             if (name == to_string(mode)) c.free_mode = mode;
         }});
    k.push_back(
        {"free_phase", "r", "1/(N m)^2", "1e-4", "control weight r of eq. 53: running cost 1/2 dt r tau^T tau",
         [](const YAML::Node& n, const std::string& w, TaskConfig& c) { c.free_r = as_number(n, w, "free_phase.r"); }});
    k.push_back({"free_phase", "qf", "-", "1", "terminal weight: Qf = qf I (eq. 53)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.free_qf = as_number(n, w, "free_phase.qf");
                 }});
    k.push_back({"free_phase", "max_iterations", "-", "200", "iLQR iteration limit",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.free_max_iterations = as_int(n, w, "free_phase.max_iterations");
                 }});
    k.push_back({"free_phase", "clearance_weight", "1/(s m^2)", "1e3",
                 "not in the paper: running penalty 1/2 dt w max(0, Phi + margin)^2 that keeps the planned swing off "
                 "the surface (0 = off: eq. 53 alone, whose optimum passes through it)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.free_clearance.weight = as_number(n, w, "free_phase.clearance_weight");
                 }});
    k.push_back({"free_phase", "clearance_margin", "m", "0.0005",
                 "distance the clearance penalty keeps from the surface",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.free_clearance.margin = as_number(n, w, "free_phase.clearance_margin");
                 }});
    k.push_back({"free_phase", "clearance_ramp", "s", "0.15",
                 "the margin shrinks linearly to 0 over this last part of the free phase, so the target on the surface "
                 "stays reachable",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.free_clearance.ramp = as_number(n, w, "free_phase.clearance_ramp");
                 }});
    // contact phase
    k.push_back({"contact_phase", "theta0_deg", "deg", "[60, 30, 36.8699]",
                 "constrained equilibrium posture (n); the paper prints 37 for the last",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.theta0 = as_vector(n, w, "contact_phase.theta0_deg") * kDeg;
                 }});
    k.push_back({"contact_phase", "project_theta0", "-", "false",
                 "project theta0 onto the surface (Phi = 0) before linearising",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.project_theta0 = as_bool(n, w, "contact_phase.project_theta0");
                 }});
    k.push_back({"contact_phase", "lambda0", "N", "0.1",
                 "equilibrium multiplier: the force the controller is linearised about",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.lambda0 = as_number(n, w, "contact_phase.lambda0");
                 }});
    k.push_back({"contact_phase", "lambda_ref", "N", "0.1",
                 "force reference in the cost 1/2 dt r1 (lambda - lambda_ref)^2; null = the printed eq. 54",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   if (n.IsNull())
                     c.lambda_ref.reset();
                   else
                     c.lambda_ref = as_number(n, w, "contact_phase.lambda_ref");
                 }});
    k.push_back({"contact_phase", "r1", "1/N^2", "1e-3", "multiplier weight r1 of eq. 54",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.contact_r1 = as_number(n, w, "contact_phase.r1");
                 }});
    k.push_back({"contact_phase", "r2", "1/(N m)^2", "1e-4", "torque weight r2 of eq. 54",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.contact_r2 = as_number(n, w, "contact_phase.r2");
                 }});
    k.push_back({"contact_phase", "qf", "-", "1", "terminal weight: Qf = qf I (eq. 54)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.contact_qf = as_number(n, w, "contact_phase.qf");
                 }});
    k.push_back({"contact_phase", "horizon", "-", "switch_to_end",
                 "design window of Theorem 2: switch_to_end (t_switch..t_final) or paper_window (t_contact..t_final)",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.contact_horizon =
                       as_choice(n, w, "contact_phase.horizon", {"switch_to_end", "paper_window"}) == "switch_to_end"
                           ? ContactHorizon::SwitchToEnd
                           : ContactHorizon::PaperWindow;
                 }});
    // success: the verdict on the tap (summary.json "outcome", the CLI's exit status 3)
    k.push_back(
        {"success", "lambda_tolerance", "N", shortest(d.success_lambda_tolerance),
         "the force is held when lambda at t_final is within this of lambda_ref (of lambda0 without a lambda_ref)",
         [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
           c.success_lambda_tolerance = as_number(n, w, "success.lambda_tolerance");
         }});
    k.push_back({"success", "posture_tolerance_deg", "deg", shortest(d.success_posture_tolerance, kDeg),
                 "the posture is held when every joint ends within this of theta0",
                 [](const YAML::Node& n, const std::string& w, TaskConfig& c) {
                   c.success_posture_tolerance = as_number(n, w, "success.posture_tolerance_deg") * kDeg;
                 }});
    return k;
  }();
  return keys;
}

//! The shortest decimal that reads back as exactly `v` (at most 17 significant digits), or, with a
//! scale (degrees), the shortest whose value times the scale is exactly v: 60 deg, not 59.999999999999993.
std::string shortest(Scalar v, Scalar scale) {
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

//! How each schema key is written back (nullopt: the key is left out, e.g. model.n for the paper preset).
using Emit = std::function<std::optional<std::string>(const TaskConfig&)>;
const std::vector<std::pair<std::string, Emit>>& emitters() {
  static const std::vector<std::pair<std::string, Emit>> e = {
      {"model.preset", [](const TaskConfig& c) { return c.model_preset; }},
      {"model.n",
       [](const TaskConfig& c) -> std::optional<std::string> {
         if (c.model_preset != "uniform") return std::nullopt;
         return std::to_string(c.chain.lengths.size());
       }},
      {"model.lengths", [](const TaskConfig& c) { return list17(c.chain.lengths); }},
      {"model.masses", [](const TaskConfig& c) { return list17(c.chain.masses); }},
      {"model.com_offsets", [](const TaskConfig& c) { return list17(c.chain.com_offsets); }},
      {"model.inertias", [](const TaskConfig& c) { return list17(c.chain.inertias); }},
      {"model.gravity", [](const TaskConfig& c) { return list17(c.chain.gravity); }},
      {"surface.normal", [](const TaskConfig& c) { return list17(c.surface_normal); }},
      {"surface.offset", [](const TaskConfig& c) { return num17(c.surface_offset); }},
      {"surface.shift", [](const TaskConfig& c) { return num17(c.surface_shift); }},
      {"surface.contact",
       [](const TaskConfig& c) {
         return std::string(c.contact_model == ContactModel::Bilateral ? "bilateral" : "unilateral");
       }},
      {"surface.restitution", [](const TaskConfig& c) { return num17(c.restitution); }},
      {"start.theta_deg", [](const TaskConfig& c) { return list17(c.theta_start, kDeg); }},
      {"start.thetadot_deg_s", [](const TaskConfig& c) { return list17(c.thetadot_start, kDeg); }},
      {"timing.dt", [](const TaskConfig& c) { return num17(c.dt); }},
      {"timing.t_contact", [](const TaskConfig& c) { return num17(c.t_contact); }},
      {"timing.t_switch", [](const TaskConfig& c) { return num17(c.t_switch); }},
      {"timing.t_final", [](const TaskConfig& c) { return num17(c.t_final); }},
      {"timing.substeps", [](const TaskConfig& c) { return std::to_string(c.substeps); }},
      {"free_phase.mode", [](const TaskConfig& c) { return std::string(to_string(c.free_mode)); }},
      {"free_phase.r", [](const TaskConfig& c) { return num17(c.free_r); }},
      {"free_phase.qf", [](const TaskConfig& c) { return num17(c.free_qf); }},
      {"free_phase.max_iterations", [](const TaskConfig& c) { return std::to_string(c.free_max_iterations); }},
      {"free_phase.clearance_weight", [](const TaskConfig& c) { return num17(c.free_clearance.weight); }},
      {"free_phase.clearance_margin", [](const TaskConfig& c) { return num17(c.free_clearance.margin); }},
      {"free_phase.clearance_ramp", [](const TaskConfig& c) { return num17(c.free_clearance.ramp); }},
      {"contact_phase.theta0_deg", [](const TaskConfig& c) { return list17(c.theta0, kDeg); }},
      {"contact_phase.project_theta0",
       [](const TaskConfig& c) { return std::string(c.project_theta0 ? "true" : "false"); }},
      {"contact_phase.lambda0", [](const TaskConfig& c) { return num17(c.lambda0); }},
      {"contact_phase.lambda_ref",
       [](const TaskConfig& c) { return c.lambda_ref ? num17(*c.lambda_ref) : std::string("null"); }},
      {"contact_phase.r1", [](const TaskConfig& c) { return num17(c.contact_r1); }},
      {"contact_phase.r2", [](const TaskConfig& c) { return num17(c.contact_r2); }},
      {"contact_phase.qf", [](const TaskConfig& c) { return num17(c.contact_qf); }},
      {"contact_phase.horizon",
       [](const TaskConfig& c) {
         return std::string(c.contact_horizon == ContactHorizon::SwitchToEnd ? "switch_to_end" : "paper_window");
       }},
      {"success.lambda_tolerance", [](const TaskConfig& c) { return num17(c.success_lambda_tolerance); }},
      {"success.posture_tolerance_deg",
       [](const TaskConfig& c) { return shortest(c.success_posture_tolerance, kDeg); }},
  };
  return e;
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
  TaskConfig cfg = TaskConfig::paper();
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
      k.apply(node, where_of(source, node), cfg);
    } catch (const InvalidArgument&) {
      throw;
    } catch (const std::exception& e) {
      fail(where_of(source, node), k.section + "." + k.name, e.what());
    }
  }
  // At rest unless start.thetadot_deg_s is given, for any n (the default was the paper's 3 zeros).
  const YAML::Node start = root["start"];
  if (!(start && start.IsMap() && start["thetadot_deg_s"])) cfg.thetadot_start = VecX::Zero(cfg.chain.dof());
  // With preset uniform and n given, the paper's 3-joint postures no longer fit: say so by key.
  try {
    cfg.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("config " + source + ": " + e.what());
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
    throw InvalidArgument(bounded(one_clean_line(e.what())));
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
    const std::string full = k.section + "." + k.name;
    const auto it = std::find_if(emitters().begin(), emitters().end(), [&](const auto& e) { return e.first == full; });
    if (it == emitters().end()) throw std::logic_error("write_task_yaml: no writer for schema key " + full);
    const std::optional<std::string> value = it->second(config);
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
