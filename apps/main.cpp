// finger_lq: the command-line front end. Until the tapping task exists it describes the
// paper's finger at its contact posture (tip position, J, M).
#include <CLI/CLI.hpp>

#include <cmath>
#include <iostream>

#include "finger_lq/errors.hpp"
#include "finger_lq/version.hpp"
#include "io/describe.hpp"

int main(int argc, char** argv) {
  CLI::App app{"finger_lq: optimal control of a fingertip's transition from free motion to contact force"};
  std::string config;
  app.add_option("--config", config, "task file (YAML)")->required();
  app.set_version_flag("--version", std::string(finger_lq::version));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const auto section = finger_lq::io::load_model_section(config);
    finger_lq::io::describe_posture(std::cout, section.params, section.theta0_deg * M_PI / 180.0);
  } catch (const finger_lq::InvalidArgument& e) {
    std::cerr << "finger_lq: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "finger_lq: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
