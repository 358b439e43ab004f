#include "io/describe.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <iomanip>

#include "finger_lq/errors.hpp"
#include "finger_lq/model/chain.hpp"

namespace finger_lq::io {
namespace {

VecX read_vector(const YAML::Node& node, const std::string& key) {
  if (!node.IsSequence()) throw InvalidArgument(key + ": expected a list of numbers");
  VecX v(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) {
    try {
      v[static_cast<Eigen::Index>(i)] = node[i].as<double>();
    } catch (const YAML::Exception&) {
      throw InvalidArgument(key + "[" + std::to_string(i) + "]: expected a number");
    }
  }
  return v;
}

}  // namespace

ModelSection load_model_section(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InvalidArgument("config: cannot read file '" + path + "'");
  } catch (const YAML::ParserException& e) {
    throw InvalidArgument("config: malformed YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                          std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  ModelSection out;
  const YAML::Node model = root["model"];
  if (model) {
    const std::string preset = model["preset"] ? model["preset"].as<std::string>() : "paper";
    if (preset == "paper") {
      out.params = ChainParams::paper();
    } else {
      throw InvalidArgument("model.preset: expected 'paper', got '" + preset + "'");
    }
    if (model["lengths"]) out.params.lengths = read_vector(model["lengths"], "model.lengths");
    if (model["masses"]) out.params.masses = read_vector(model["masses"], "model.masses");
  }
  out.params.validate();
  const YAML::Node contact = root["contact"];
  out.theta0_deg = (contact && contact["theta0_deg"]) ? read_vector(contact["theta0_deg"], "contact.theta0_deg")
                                                      : (VecX(3) << 60.0, 30.0, 36.8699).finished();
  detail::require_size(out.theta0_deg.size(), out.params.dof(), "config", "contact.theta0_deg");
  return out;
}

void describe_posture(std::ostream& os, const ChainParams& params, const VecX& theta) {
  const Chain<Dynamic> chain(params);
  const Eigen::IOFormat fmt(8, 0, ", ", "\n", "  [", "]");
  os << std::setprecision(8);
  os << "finger: " << chain.dof() << " links, lengths " << params.lengths.transpose() << " m, masses "
     << params.masses.transpose() << " kg\n";
  os << "theta [deg]: " << (theta * 180.0 / M_PI).transpose() << "\n";
  os << "fingertip p = H(theta) [m]: " << chain.fingertip(theta).transpose() << "\n";
  os << "J(theta) [m/rad]:\n" << chain.jacobian(theta).format(fmt) << "\n";
  os << "M(theta) [kg m^2]:\n" << chain.mass_matrix(theta).format(fmt) << "\n";
}

}  // namespace finger_lq::io
