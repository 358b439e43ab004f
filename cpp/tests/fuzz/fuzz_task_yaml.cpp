// libFuzzer target for the task loader (YAML text -> TaskConfig -> validation).
//
// The contract under test: every input ends in a valid TaskConfig or in finger_lq::InvalidArgument,
// the loader's one documented exception. Anything else (a crash, a sanitizer report, a hang, a
// yaml-cpp exception or std::bad_alloc escaping) is a finding: the exception leaves this function,
// std::terminate aborts, and libFuzzer saves the input.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "finger_lq/errors.hpp"
#include "io/task_yaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const finger_lq::TaskConfig cfg = finger_lq::io::load_task_yaml(text, "<fuzz>");
    // A config the loader accepts has passed validate(): re-validating must not throw, and the
    // numbers the run depends on are finite.
    cfg.validate();
    if (!std::isfinite(cfg.dt) || !std::isfinite(cfg.t_final) || !cfg.theta_start.allFinite()) std::abort();
    // ... and the step count a run will allocate for is within the documented limit.
    if (cfg.steps_total() < 1 || cfg.steps_total() > 10'000'000) std::abort();
  } catch (const finger_lq::InvalidArgument& e) {
    if (std::string(e.what()).empty()) std::abort();  // every error says what was wrong
  }
  return 0;
}
