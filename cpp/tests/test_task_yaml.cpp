// The task-file loader: the shipped configs load, defaults equal TaskConfig::defaults(), and each
// kind of bad input gives one clear InvalidArgument naming the place and the key.
#include <fcntl.h>
#include <sys/file.h>

#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/output_folder.hpp"
#include "io/task_yaml.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
//! The message of the E that `call` throws ("no error" if it returns): one helper for every
//! error-message test here, each naming the exception type the API documents.
template <class E, class F>
std::string message_of(F&& call) {
  try {
    call();
  } catch (const E& e) {
    return e.what();
  }
  return "no error";
}
std::string error_of(const std::string& yaml) {
  return message_of<InvalidArgument>([&] { io::load_task_yaml(yaml, "task.yaml"); });
}
bool has(const std::string& s, const std::string& part) {
  const bool ok = s.find(part) != std::string::npos;
  if (!ok) MESSAGE("message was: " << s);
  return ok;
}
}  // namespace

// An empty file is the shipped defaults: the paper's task with the any-finger contact design (zoh, equilibrium),
// key for key (equal text: equal values, each number written exactly).
TEST_CASE("EmptyTaskIsTheShippedDefaults") {
  const TaskConfig c = io::load_task_yaml("", "empty");
  const TaskConfig p = TaskConfig::paper();
  CHECK(c.theta_start == p.theta_start);
  CHECK(c.theta0 == p.theta0);
  CHECK(c.lambda_ref.has_value());
  CHECK(io::write_task_yaml(c) == io::write_task_yaml(TaskConfig::defaults()));
  CHECK(c.contact_discretisation == Discretisation::ZeroOrderHold);
  CHECK(c.contact_torque_reference == TorqueReference::Equilibrium);
  // The defaults differ from the paper task in those two keys only.
  TaskConfig d = TaskConfig::defaults();
  d.contact_discretisation = p.contact_discretisation;
  d.contact_torque_reference = p.contact_torque_reference;
  CHECK(io::write_task_yaml(d) == io::write_task_yaml(p));
}

TEST_CASE("DegreesAreConvertedAndNullClearsTheForceReference") {
  const TaskConfig c = io::load_task_yaml(
      "start: {theta_deg: [80, 20, 30]}\ncontact_phase: {lambda_ref: null}\ntiming: {t_switch: 0.3}\n");
  CHECK(c.theta_start[0] == doctest::Approx(80 * M_PI / 180).epsilon(1e-15));  // one multiplication
  CHECK(!c.lambda_ref.has_value());
  CHECK(c.t_switch == 0.3);
}

TEST_CASE("ShippedConfigsLoad") {
  for (const char* f : {"paper.yaml", "paper_as_printed.yaml"}) {
    const std::string path = std::string(FINGER_LQ_APPS_DIR) + "/" + f;
    CHECK_NOTHROW(io::load_task_file(path));
  }
  CHECK(!io::load_task_file(std::string(FINGER_LQ_APPS_DIR) + "/paper_as_printed.yaml").lambda_ref.has_value());
}

TEST_CASE("MalformedYamlGivesLineAndColumn") {
  CHECK(has(error_of("timing:\n  dt: [0.001\n"), "task.yaml:3:1: malformed YAML"));
}

TEST_CASE("UnknownKeyIsNamedWithDidYouMean") {
  CHECK(has(error_of("timing:\n  t_swich: 0.3\n"),
            "task.yaml:2:3: timing.t_swich: unknown key (did you mean 't_switch'?)"));
  CHECK(has(error_of("timming: {dt: 0.001}\n"), "timming: unknown section (did you mean 'timing'?)"));
}

TEST_CASE("WrongTypesAndSizesAreNamed") {
  CHECK(has(error_of("timing: {dt: fast}\n"), "timing.dt: expected a number, got 'fast'"));
  CHECK(has(error_of("start: {theta_deg: [1, 2]}\n"), "start.theta_deg must have size 3, got 2"));
  CHECK(has(error_of("model: {masses: [0.05, 0, 0.03]}\n"), "masses[1] must be > 0"));
  CHECK(has(error_of("model: {lengths: [0.06, -0.06, 0.05]}\n"), "lengths[1] must be > 0"));
  CHECK(has(error_of("timing: {dt: 0}\n"), "timing.dt must be > 0"));
  CHECK(has(error_of("timing: {dt: .nan}\n"), "timing.dt: expected a finite number"));
  CHECK(has(error_of("free_phase: {mode: fastest}\n"), "free_phase.mode: expected one of robust, paper, ddp"));
  CHECK(has(error_of("free_phase: {clearance_method: barrier}\n"),
            "free_phase.clearance_method: expected one of augmented_lagrangian, penalty, got 'barrier'"));
  CHECK(has(error_of("free_phase: {clearance_tolerance: 0}\n"), "free_phase.clearance_tolerance must be > 0"));
  CHECK(has(error_of("free_phase: {clearance_tolerance: -1e-9}\n"), "free_phase.clearance_tolerance must be > 0"));
  CHECK(has(error_of("model: {n: 4}\n"), "model.n: is only for model.preset: uniform"));
}

TEST_CASE("BadReplanningKeysAreNamed") {
  CHECK(has(error_of("free_phase: {replan_every: -1}\n"), "free_phase.replan_every must be >= 0"));
  CHECK(has(error_of("free_phase: {replan_every: 2.5}\n"), "free_phase.replan_every: expected a whole number"));
  CHECK(has(error_of("free_phase: {replan_every: 10, replan_iterations: 0}\n"),
            "free_phase.replan_iterations must lie in [1, free_phase.max_iterations = 200]"));
  CHECK(has(error_of("free_phase: {max_iterations: 5, replan_every: 1, replan_iterations: 6}\n"),
            "free_phase.replan_iterations must lie in [1, free_phase.max_iterations = 5]"));
  CHECK(error_of("free_phase: {replan_every: 10, replan_iterations: 3}\n") == "no error");
  CHECK(error_of("free_phase: {max_iterations: 1}\n") == "no error");  // no re-plans: the cap is not checked
}

TEST_CASE("SwitchOutsideTheTaskAndStartThroughTheSurfaceAreRejected") {
  CHECK(has(error_of("timing: {t_switch: 0.55}\n"), "timing.t_switch must lie in [0, t_contact]"));
  CHECK(has(error_of("timing: {t_switch: -0.1}\n"), "timing.t_switch must lie in [0, t_contact]"));
  CHECK(has(error_of("start: {theta_deg: [60, 30, 30]}\n"),
            "start.theta_deg puts the fingertip on or through the surface"));
}

TEST_CASE("UniformPresetNeedsMatchingPostures") {
  CHECK(has(error_of("model: {preset: uniform, n: 4}\n"), "start.theta_deg must have size 4, got 3"));
}

// Regression: the step-count limit was checked on lround(t_final / dt) converted to int, and lround
// of a ratio beyond long's range is unspecified (0 here), so dt = 1e-300 passed validation.
TEST_CASE("HugeStepCountIsRejectedNotWrappedToZero") {
  CHECK(has(error_of("timing: {dt: 1e-300}\n"), "timing.t_final / timing.dt must be at most 1e7 steps"));
  CHECK(has(error_of("timing: {dt: 1e-8}\n"), "at most 1e7 steps"));
}

// Regression (found by the fuzzer in CI, cpp/tests/fuzz/corpus/regression_zero_steps.yaml): the grid
// check is relative to dt, so t_contact = 1e-9 s with dt = 1 s passed as "step 0" and a task of zero
// steps reached the solvers (the CLI then failed late, on the contact design's horizon).
TEST_CASE("SubStepTimesAreRejectedNotRunAsZeroSteps") {
  CHECK(has(error_of("timing: {dt: 1, t_contact: 1.0e-9, t_switch: 0, t_final: 2.0e-9}\n"),
            "timing.t_contact must be at least one timing.dt step, got 1e-09 s with dt = 1 s"));
  CHECK(has(error_of("timing: {dt: 0.001, t_contact: 0.5, t_switch: 0.35, t_final: 0.5000000001}\n"),
            "timing.t_final must be at least one timing.dt step after timing.t_contact"));
  // 1 + 1 steps: fine, with the weights as given. With the finger-scaled weights (the default) a task 500 times
  // shorter than the paper's scales the torque weight by (1/500)^3 out of its range, which is named.
  CHECK(error_of("timing: {dt: 0.001, t_contact: 0.001, t_switch: 0, t_final: 0.002}\ndesign: {weights: absolute}\n") ==
        "no error");
  CHECK(has(error_of("timing: {dt: 0.001, t_contact: 0.001, t_switch: 0, t_final: 0.002}\n"),
            "free_phase.r scaled to this finger (design.weights: finger_scaled)"));
}

// Regression (found by the fuzzer, cpp/tests/fuzz/corpus/regression_complex_key.yaml): a list or a map
// used as a key ("? [a, b]") made as<std::string>() throw yaml-cpp's TypedBadConversion, an
// undocumented exception type, out of the loader.
TEST_CASE("NonScalarKeyIsAnInvalidArgumentNotAYamlCppException") {
  CHECK(
      has(error_of("start:\n? theta_deg: [20, 1]\n  g: 1\n"), "expected a key name, got a list or a mapping as a key"));
  CHECK(has(error_of("? [timing, start]\n: 1\n"), "task.yaml:1:3: task: expected a key name"));
  CHECK(has(error_of("timing:\n  {dt: 1}: 0.001\n"), "expected a key name"));
}

// Regression (found by the hypothesis tests): yaml-cpp quotes one byte of a multi-byte character
// ("unknown escape character: \xC3"), and Python could not decode the cut UTF-8 sequence, so the
// error arrived as UnicodeDecodeError; a quoted value with a control character broke the one line.
TEST_CASE("MessagesAreOneLineOfValidUtf8") {
  const std::string m = error_of("\"\\\xC3\x93\"\n");
  CHECK(has(m, "malformed YAML: unknown escape character: \\xC3"));
  CHECK(m.find('\xC3') == std::string::npos);
  const std::string quoted = error_of("timing: {dt: \"0.1\\n\\u00d3\"}\n");
  CHECK(has(quoted, "expected a number, got '0.1\\x0A\xC3\x93'"));  // a valid character stays as it is
  CHECK(quoted.find('\n') == std::string::npos);
}

// Regression: a bad list element was located as "task.yaml:1:10:1:20" (the list's place, then the
// element's): the element's own place replaces the list's.
TEST_CASE("ListElementLocationIsNotDoubled") {
  CHECK(has(error_of("start: {theta_deg: [1, 2, x]}\n"),
            "config task.yaml:1:27: start.theta_deg[2]: expected a number, got 'x'"));
}

// apps/paper.yaml and TaskConfig::paper() are the same task, key for key (write_task_yaml writes every
// key; equal text means equal values, since each number is written as the shortest exact decimal).
TEST_CASE("ShippedConfigsAreThePresetsKeyForKey") {
  CHECK(io::write_task_yaml(io::load_task_file(FINGER_LQ_APPS_DIR "/paper.yaml")) ==
        io::write_task_yaml(TaskConfig::paper()));
  CHECK(io::write_task_yaml(io::load_task_file(FINGER_LQ_APPS_DIR "/paper_as_printed.yaml")) ==
        io::write_task_yaml(TaskConfig::paper_as_printed()));
}

// write_task_yaml then load_task_yaml gives back the same config, for a config far from the defaults.
TEST_CASE("WrittenTaskReadsBackTheSame") {
  TaskConfig c = io::load_task_yaml(
      "model: {preset: uniform, n: 4, gravity: [0, -9.81]}\n"
      "start: {theta_deg: [100, 5, 5, 5], thetadot_deg_s: [1, 2, 3, 4]}\n"
      "contact_phase: {theta0_deg: [85, 1, 1, 1], project_theta0: true, lambda_ref: null, horizon: paper_window}\n"
      "surface: {normal: [1, 0.25], offset: -0.003, contact: unilateral, restitution: 0.2}\n"
      "free_phase: {mode: ddp, r: 3.3e-5, clearance_weight: 0}\ntiming: {dt: 0.002, t_switch: 0.3, substeps: 3}\n");
  const std::string text = io::write_task_yaml(c);
  const TaskConfig d = io::load_task_yaml(text);
  CHECK(io::write_task_yaml(d) == text);
  CHECK(d.theta_start == c.theta_start);  // the radians exactly, through degrees
  CHECK(d.thetadot_start == c.thetadot_start);
  CHECK(d.chain.lengths == c.chain.lengths);
  CHECK(d.surface_normal == c.surface_normal);
  CHECK(!d.lambda_ref.has_value());
  CHECK(d.free_mode == IlqrMode::Ddp);
  CHECK(d.contact_horizon == ContactHorizon::PaperWindow);
}

// ---- The one key table: reader, writer, schema and the enums' names cannot drift apart.

namespace {
//! One row of `finger_lq --schema` (write_task_schema's Markdown table).
struct SchemaRow {
  std::string key, unit, default_text, doc;
};
std::vector<SchemaRow> schema_rows() {
  std::ostringstream os;
  io::write_task_schema(os);
  std::istringstream in(os.str());
  std::vector<SchemaRow> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    // "| `key` | unit | default | meaning |": only the meaning may hold " | ", so split the first three off.
    SchemaRow r;
    std::size_t at = 3, end = line.find("` | ", at);
    r.key = line.substr(at, end - at);
    at = end + 4, end = line.find(" | ", at);
    r.unit = line.substr(at, end - at);
    at = end + 3, end = line.find(" | ", at);
    r.default_text = line.substr(at, end - at);
    at = end + 3;
    r.doc = line.substr(at, line.size() - 2 - at);
    rows.push_back(r);
  }
  return rows;
}
//! The keys of a written task file, "section.name" -> value text, in the order written.
std::vector<std::pair<std::string, std::string>> written_keys(const std::string& yaml) {
  std::istringstream in(yaml);
  std::vector<std::pair<std::string, std::string>> out;
  std::string section;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] != ' ') {
      section = line.substr(0, line.size() - 1);  // "model:"
      continue;
    }
    const std::size_t colon = line.find(": ");
    out.emplace_back(section + "." + line.substr(2, colon - 2), line.substr(colon + 2));
  }
  return out;
}
std::vector<std::string> keys_of(const std::vector<std::pair<std::string, std::string>>& written) {
  std::vector<std::string> keys;
  for (const auto& kv : written) keys.push_back(kv.first);
  return keys;
}
std::vector<std::string> keys_of(const std::vector<SchemaRow>& rows) {
  std::vector<std::string> keys;
  for (const auto& r : rows) keys.push_back(r.key);
  return keys;
}
//! The schema's defaults that are not write_task_yaml(TaskConfig::defaults())'s text, each for its reason
//! (task_yaml.cpp says it beside the key): model.n is left out of the paper task and is 3 for a uniform
//! preset without it; model.com_offsets follows model.lengths unless given.
const std::vector<std::pair<std::string, std::string>> kDefaultsNotWritten = {{"model.n", "3"},
                                                                              {"model.com_offsets", "= lengths"}};
//! Every key away from TaskConfig::defaults(), each number different from every other one of its kind, in the
//! writer's own text (the shortest decimal that reads back exactly), so that it is also what write gives.
const char* const kEveryKeyChanged =
    "model:\n"
    "  preset: uniform\n"
    "  n: 4\n"
    "  lengths: [0.05, 0.045, 0.04, 0.035]\n"
    "  masses: [0.04, 0.035, 0.03, 0.025]\n"
    "  com_offsets: [0.025, 0.02, 0.018, 0.015]\n"
    "  inertias: [1e-05, 2e-05, 3e-05, 4e-05]\n"
    "  gravity: [0.5, -9.81]\n"
    "surface:\n"
    "  normal: [1, 0.25]\n"
    "  offset: -0.003\n"
    "  shift: 0.0007\n"
    "  contact: unilateral\n"
    "  restitution: 0.2\n"
    "  friction: 0.6\n"
    "actuator:\n"
    "  delay: 0.004\n"
    "  time_constant: 0.03\n"
    "start:\n"
    "  theta_deg: [100, 5, 6, 7]\n"
    "  thetadot_deg_s: [1, 2, 3, 4]\n"
    "timing:\n"
    "  dt: 0.002\n"
    "  t_contact: 0.4\n"
    "  t_switch: 0.3\n"
    "  t_final: 0.5\n"
    "  substeps: 3\n"
    "free_phase:\n"
    "  mode: ddp\n"
    "  r: 3.3e-05\n"
    "  qf: 2\n"
    "  max_iterations: 50\n"
    "  clearance_weight: 500\n"
    "  clearance_margin: 0.0004\n"
    "  clearance_ramp: 0.1\n"
    "  clearance_method: penalty\n"
    "  clearance_tolerance: 2e-09\n"
    "  landing_weight: 0.5\n"
    "  landing_band: 0.002\n"
    "  replan_every: 7\n"
    "  replan_iterations: 3\n"
    "contact_phase:\n"
    "  theta0_deg: [85, 1, 2, 3]\n"
    "  project_theta0: true\n"
    "  lambda0: 0.2\n"
    "  lambda_ref: 0.15\n"
    "  force_angle_deg: 15\n"
    "  force_vector_N: [0.14488887394336025, 0.03882285676537811]\n"  // 0.15 N at 15 deg, to 1e-16
    "  r1: 0.002\n"
    "  r2: 0.0003\n"
    "  qf: 3\n"
    "  horizon: paper_window\n"
    "  torque_reference: zero\n"
    "  switch: touchdown_or_time\n"
    "  approach_speed: 0.03\n"
    "design:\n"
    "  weights: absolute\n"
    "  discretisation: euler\n"
    "  stability_check: error\n"
    "success:\n"
    "  lambda_tolerance: 0.02\n"
    "  posture_tolerance_deg: 0.25\n";
}  // namespace

// Every schema key is written and every written key is in the schema, in the schema's order. Exact (a list
// compare): write_task_yaml walks the same table the schema is printed from, and a key the writer skipped
// or one it invented would show as a difference. The paper task leaves model.n out (its only optional key).
TEST_CASE("TheWriterWritesEverySchemaKeyAndNoOther") {
  const std::vector<std::string> schema = keys_of(schema_rows());
  REQUIRE(!schema.empty());
  CHECK(keys_of(written_keys(io::write_task_yaml(io::load_task_yaml(kEveryKeyChanged)))) == schema);
  std::vector<std::string> paper = schema;
  paper.erase(std::find(paper.begin(), paper.end(), "model.n"));
  CHECK(keys_of(written_keys(io::write_task_yaml(TaskConfig::paper()))) == paper);
}

// The schema's default column is the writer's text for TaskConfig::defaults(), key for key. Exact (string
// equality): the schema computes it with that writer, so only a default typed by hand could differ; the
// two that are (kDefaultsNotWritten) are checked to say what the loader does without them.
TEST_CASE("TheSchemaDefaultsAreTheWrittenDefaults") {
  const auto written = written_keys(io::write_task_yaml(TaskConfig::defaults()));
  std::string defaults_yaml, section;
  for (const SchemaRow& row : schema_rows()) {
    const auto exception = std::find_if(kDefaultsNotWritten.begin(), kDefaultsNotWritten.end(),
                                        [&](const auto& kv) { return kv.first == row.key; });
    if (exception != kDefaultsNotWritten.end()) {
      CHECK_MESSAGE(row.default_text == exception->second, row.key);
      continue;
    }
    const auto it = std::find_if(written.begin(), written.end(), [&](const auto& kv) { return kv.first == row.key; });
    REQUIRE_MESSAGE(it != written.end(), row.key);
    CHECK_MESSAGE(row.default_text == it->second, row.key);
    const std::string sec = row.key.substr(0, row.key.find('.'));
    if (sec != section) defaults_yaml += (section = sec) + ":\n";
    defaults_yaml += "  " + row.key.substr(sec.size() + 1) + ": " + row.default_text + "\n";
  }
  // The defaults as a task file are TaskConfig::defaults() (equal text: equal values, each number exact).
  CHECK(io::write_task_yaml(io::load_task_yaml(defaults_yaml)) == io::write_task_yaml(TaskConfig::defaults()));
  // What the two exceptions say: a uniform preset without n has 3 links; offsets follow the lengths.
  CHECK(io::load_task_yaml("model: {preset: uniform}\n").dof() == 3);
  const TaskConfig longer = io::load_task_yaml("model: {lengths: [0.07, 0.06, 0.05]}\n");
  CHECK(longer.chain.com_offsets == longer.chain.lengths);
}

// Write then read a config that differs from the paper task in every key gives it back, field for field.
// Exact (==, not Approx): each number is written as the shortest decimal that reads back as the same
// double, and the degrees here are short decimals, which come back as the same radians. The input is in
// the writer's own text, so writing it back gives the same bytes; distinct values in every key let a
// reader and a writer that disagree on the field show.
TEST_CASE("EveryKeyRoundTripsAwayFromItsDefault") {
  const TaskConfig c = io::load_task_yaml(kEveryKeyChanged);
  const std::string text = io::write_task_yaml(c);
  CHECK(text.substr(text.find('\n') + 1) == kEveryKeyChanged);  // after the "# finger_lq <version>" line
  // Every key is away from its default, so this test reads and writes each one (a new key must be added).
  const auto paper = written_keys(io::write_task_yaml(TaskConfig::defaults()));
  for (const auto& kv : written_keys(text)) {
    const auto it = std::find_if(paper.begin(), paper.end(), [&](const auto& p) { return p.first == kv.first; });
    CHECK_MESSAGE((it == paper.end() || it->second != kv.second), kv.first << " is at its default " << kv.second);
  }
  const TaskConfig d = io::load_task_yaml(text);
  CHECK(d.model_preset == c.model_preset);
  CHECK(d.chain.lengths == c.chain.lengths);
  CHECK(d.chain.masses == c.chain.masses);
  CHECK(d.chain.com_offsets == c.chain.com_offsets);
  CHECK(d.chain.inertias == c.chain.inertias);
  CHECK(d.chain.gravity == c.chain.gravity);
  CHECK(d.surface_normal == c.surface_normal);
  CHECK(d.surface_offset == c.surface_offset);
  CHECK(d.surface_shift == c.surface_shift);
  CHECK(d.contact_model == c.contact_model);
  CHECK(d.restitution == c.restitution);
  CHECK(d.friction == c.friction);
  CHECK(d.force_angle == c.force_angle);
  CHECK(d.force_vector == c.force_vector);
  CHECK(d.theta_start == c.theta_start);
  CHECK(d.thetadot_start == c.thetadot_start);
  CHECK(d.dt == c.dt);
  CHECK(d.t_contact == c.t_contact);
  CHECK(d.t_switch == c.t_switch);
  CHECK(d.t_final == c.t_final);
  CHECK(d.substeps == c.substeps);
  CHECK(d.free_mode == c.free_mode);
  CHECK(d.free_r == c.free_r);
  CHECK(d.free_qf == c.free_qf);
  CHECK(d.free_max_iterations == c.free_max_iterations);
  CHECK(d.free_clearance.weight == c.free_clearance.weight);
  CHECK(d.free_clearance.margin == c.free_clearance.margin);
  CHECK(d.free_clearance.ramp == c.free_clearance.ramp);
  CHECK(d.free_clearance_method == c.free_clearance_method);
  CHECK(d.free_clearance_tolerance == c.free_clearance_tolerance);
  CHECK(d.free_landing.weight == c.free_landing.weight);
  CHECK(d.free_landing.band == c.free_landing.band);
  CHECK(d.free_replan_every == c.free_replan_every);
  CHECK(d.free_replan_iterations == c.free_replan_iterations);
  CHECK(d.theta0 == c.theta0);
  CHECK(d.project_theta0 == c.project_theta0);
  CHECK(d.lambda0 == c.lambda0);
  CHECK(d.lambda_ref == c.lambda_ref);
  CHECK(d.contact_r1 == c.contact_r1);
  CHECK(d.contact_r2 == c.contact_r2);
  CHECK(d.contact_qf == c.contact_qf);
  CHECK(d.contact_horizon == c.contact_horizon);
  CHECK(d.contact_torque_reference == c.contact_torque_reference);
  CHECK(d.contact_switch == c.contact_switch);
  CHECK(d.approach_speed == c.approach_speed);
  CHECK(d.weight_scaling == c.weight_scaling);
  CHECK(d.contact_discretisation == c.contact_discretisation);
  CHECK(d.stability_check == c.stability_check);
  CHECK(d.success_lambda_tolerance == c.success_lambda_tolerance);
  CHECK(d.success_posture_tolerance == c.success_posture_tolerance);
  // And the values are the ones given (the reader put each key in its field).
  CHECK(c.dof() == 4);
  CHECK(c.contact_model == ContactModel::Unilateral);
  CHECK(c.free_mode == IlqrMode::Ddp);
  CHECK(c.free_replan_every == 7);
  CHECK(c.free_replan_iterations == 3);
  CHECK(c.contact_horizon == ContactHorizon::PaperWindow);
  CHECK(c.contact_torque_reference == TorqueReference::Zero);
  CHECK(c.weight_scaling == WeightScaling::Absolute);
  CHECK(c.contact_discretisation == Discretisation::ExplicitEuler);
  CHECK(c.stability_check == StabilityCheck::Error);
  CHECK(c.surface_shift == 0.0007);
  CHECK(c.free_clearance.margin == 0.0004);
  CHECK(c.free_clearance_method == ClearanceMethod::Penalty);
  CHECK(c.free_clearance_tolerance == 2e-9);
  CHECK(c.success_posture_tolerance == 0.25 * M_PI / 180);
}

// Each enum key takes exactly its table's names (kContactModels, kContactHorizons, kIlqrModes,
// kModelPresets: to_string's), reads each name as that value and writes it back as that name, lists them in
// the table's order when refused, and its schema meaning names every one. Exact: the reader, the writer and
// the message all take the names from the table, so a name spelt twice could not pass.
TEST_CASE("EnumKeysUseTheirNamesTables") {
  const auto doc_of = [](const std::string& key) {
    for (const SchemaRow& r : schema_rows())
      if (r.key == key) return r.doc;
    return std::string("no such key");
  };
  const auto check_enum = [&](const std::string& section, const std::string& name,
                              const std::vector<std::string>& names, const auto& value_of, const auto& values) {
    std::string list;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const TaskConfig c = io::load_task_yaml(section + ": {" + name + ": " + names[i] + "}\n");
      CHECK(value_of(c) == values[i]);
      CHECK(has(io::write_task_yaml(c), "\n  " + name + ": " + names[i] + "\n"));
      CHECK(has(doc_of(section + "." + name), names[i]));
      list += (i ? ", " : "") + names[i];
    }
    CHECK(has(error_of(section + ": {" + name + ": nope}\n"),
              section + "." + name + ": expected one of " + list + ", got 'nope'"));
  };
  const auto names_of = [](const auto& all) {
    std::vector<std::string> names;
    for (const auto& v : all) names.push_back(to_string(v));
    return names;
  };
  check_enum(
      "surface", "contact", names_of(kContactModels), [](const TaskConfig& c) { return c.contact_model; },
      std::vector<ContactModel>(std::begin(kContactModels), std::end(kContactModels)));
  check_enum(
      "contact_phase", "horizon", names_of(kContactHorizons), [](const TaskConfig& c) { return c.contact_horizon; },
      std::vector<ContactHorizon>(std::begin(kContactHorizons), std::end(kContactHorizons)));
  check_enum(
      "free_phase", "mode", names_of(kIlqrModes), [](const TaskConfig& c) { return c.free_mode; },
      std::vector<IlqrMode>(std::begin(kIlqrModes), std::end(kIlqrModes)));
  check_enum(
      "free_phase", "clearance_method", names_of(kClearanceMethods),
      [](const TaskConfig& c) { return c.free_clearance_method; },
      std::vector<ClearanceMethod>(std::begin(kClearanceMethods), std::end(kClearanceMethods)));
  check_enum(
      "contact_phase", "torque_reference", names_of(kTorqueReferences),
      [](const TaskConfig& c) { return c.contact_torque_reference; },
      std::vector<TorqueReference>(std::begin(kTorqueReferences), std::end(kTorqueReferences)));
  check_enum(
      "design", "weights", names_of(kWeightScalings), [](const TaskConfig& c) { return c.weight_scaling; },
      std::vector<WeightScaling>(std::begin(kWeightScalings), std::end(kWeightScalings)));
  check_enum(
      "design", "discretisation", names_of(kDiscretisations),
      [](const TaskConfig& c) { return c.contact_discretisation; },
      std::vector<Discretisation>(std::begin(kDiscretisations), std::end(kDiscretisations)));
  check_enum(
      "design", "stability_check", names_of(kStabilityChecks), [](const TaskConfig& c) { return c.stability_check; },
      std::vector<StabilityCheck>(std::begin(kStabilityChecks), std::end(kStabilityChecks)));
  const std::vector<std::string> presets(std::begin(kModelPresets), std::end(kModelPresets));
  check_enum(
      "model", "preset", presets, [](const TaskConfig& c) { return c.model_preset; }, presets);
  // The defaults (what a task file's missing keys take) are each table's first entry.
  const TaskConfig d = TaskConfig::defaults();
  CHECK(d.contact_model == kContactModels[0]);
  CHECK(d.contact_horizon == kContactHorizons[0]);
  CHECK(d.free_mode == kIlqrModes[0]);
  CHECK(d.free_clearance_method == kClearanceMethods[0]);
  CHECK(d.model_preset == kModelPresets[0]);
  CHECK(d.contact_torque_reference == kTorqueReferences[0]);
  CHECK(d.weight_scaling == kWeightScalings[0]);
  CHECK(d.contact_discretisation == kDiscretisations[0]);
  CHECK(d.stability_check == kStabilityChecks[0]);
}

// The two write paths of write_file_atomic. CI's test_a_killed_run_leaves_no_partial_file (pytest) found
// that a new file was linked under a hidden temporary name and then renamed, so a kill between the
// two left ".task.yaml.<pid>.tmp" in a fresh output folder; that kill test is the regression test
// (a completed write leaves the same directory either way, so this test cannot see the window).
// Here: a new file (linked under its own name), a replaced one (temporary + rename), and a target
// that cannot be replaced, each leaving only what it should.
TEST_CASE("AtomicWriteCreatesAndReplacesLeavingOnlyTheFile") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("finger_lq_atomic_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto read = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  auto entries = [&] {
    int count = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++count;
    return count;
  };
  const fs::path file = dir / "series.csv";
  io::write_file_atomic(file.string(), "first\n");  // new: linked under its name
  CHECK(read(file) == "first\n");
  CHECK(entries() == 1);
  io::write_file_atomic(file.string(), "second, longer\n");  // existing: temporary + rename
  CHECK(read(file) == "second, longer\n");
  CHECK(entries() == 1);
  // A target that cannot be replaced (a directory) is an error naming the path, and nothing is left.
  fs::create_directories(dir / "sub");
  bool threw = false;
  try {
    io::write_file_atomic((dir / "sub").string(), "x");
  } catch (const std::runtime_error& e) {
    threw = std::string(e.what()).find("cannot write '") != std::string::npos;
  }
  CHECK(threw);
  CHECK(entries() == 2);  // series.csv and sub/, no temporary
  // The named-temporary path (a file system without O_TMPFILE), taken on purpose: a new file, a
  // replaced one, a symlink at the target replaced rather than written through, nothing left over.
  const fs::path named = dir / "summary.json";
  io::write_file_atomic(named.string(), "a\n", io::TemporaryKind::Named);
  io::write_file_atomic(named.string(), "bb\n", io::TemporaryKind::Named);
  CHECK(read(named) == "bb\n");
  const fs::path elsewhere = dir / "sub" / "victim.txt";
  { std::ofstream(elsewhere) << "keep\n"; }
  fs::create_symlink(elsewhere, dir / "task.yaml");
  io::write_file_atomic((dir / "task.yaml").string(), "new\n", io::TemporaryKind::Named);
  CHECK(!fs::is_symlink(dir / "task.yaml"));
  CHECK(read(dir / "task.yaml") == "new\n");
  CHECK(read(elsewhere) == "keep\n");
  CHECK(entries() == 4);  // series.csv, summary.json, task.yaml, sub/: no temporary
  fs::remove_all(dir);
}

namespace {
std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
std::string folder_error(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files) {
  return message_of<std::runtime_error>([&] { io::write_folder_atomic(dir, files); });
}
}  // namespace

TEST_CASE("AnOutputFolderIsWrittenAsOneSetByOneRunAtATime") {
  namespace fs = std::filesystem;
  const fs::path base = fs::temp_directory_path() / ("finger_lq_folder_" + std::to_string(::getpid()));
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path out = base / "out", staging = base / ".out.finger_lq-staging";
  const auto listing = [](const fs::path& d) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  // A new folder appears whole, and nothing is staged beside it afterwards.
  io::write_folder_atomic(out.string(), {{"series.csv", "1\n"}, {"summary.json", "{}\n"}});
  CHECK(listing(out) == std::vector<std::string>{"series.csv", "summary.json"});
  CHECK(listing(base) == std::vector<std::string>{"out"});
  // With the permissions of any folder the user creates (the umask's), not a staging folder's private ones.
  fs::create_directory(base / "plain");
  CHECK(fs::status(out).permissions() == fs::status(base / "plain").permissions());
  fs::remove(base / "plain");
  // A second set replaces the first as a whole: a figure of the old run does not survive beside it.
  { std::ofstream(out / "fig2_joint_angles.png") << "old figure"; }
  io::write_folder_atomic(out.string(), {{"series.csv", "2\n"}, {"task.yaml", "t\n"}});
  CHECK(listing(out) == std::vector<std::string>{"series.csv", "task.yaml"});
  CHECK(read_file(out / "series.csv") == "2\n");
  CHECK(listing(base) == std::vector<std::string>{"out"});
  // A failure while staging (here a name that cannot be created) leaves the old set untouched.
  CHECK(has(folder_error(out.string(), {{"series.csv", "3\n"}, {"no/such/dir.csv", "x"}}), "cannot write"));
  CHECK(read_file(out / "series.csv") == "2\n");
  CHECK(listing(base) == std::vector<std::string>{"out"});
  // A second run writing the same folder now is told so (the staging folder is locked), and writes nothing.
  REQUIRE(::mkdir(staging.c_str(), 0700) == 0);
  const int held = ::open(staging.c_str(), O_RDONLY | O_DIRECTORY);
  REQUIRE(::flock(held, LOCK_EX | LOCK_NB) == 0);
  CHECK(has(folder_error(out.string(), {{"series.csv", "4\n"}}), "is being written by another finger_lq run"));
  CHECK(read_file(out / "series.csv") == "2\n");
  ::close(held);
  // A killed run's staging folder (here with a planted symlink in it) is cleared, not written through.
  const fs::path victim = base / "victim.txt";
  { std::ofstream(victim) << "keep\n"; }
  fs::create_symlink(victim, staging / "series.csv");
  io::write_folder_atomic(out.string(), {{"series.csv", "5\n"}});
  CHECK(read_file(out / "series.csv") == "5\n");
  CHECK(read_file(victim) == "keep\n");
  CHECK(listing(base) == std::vector<std::string>{"out", "victim.txt"});
  // A folder holding other files is refused, before anything is written, and kept as it is.
  const fs::path mine = base / "mine";
  fs::create_directories(mine);
  { std::ofstream(mine / "notes.txt") << "mine\n"; }
  CHECK(
      has(folder_error(mine.string(), {{"series.csv", "6\n"}}), "holds files a run does not write (e.g. 'notes.txt')"));
  CHECK(has(message_of<std::runtime_error>([&] { io::ensure_writable_directory(mine.string()); }),
            "holds files a run does not write"));
  CHECK(listing(mine) == std::vector<std::string>{"notes.txt"});
  // The pre-run check creates nothing but parents: a run that fails before writing leaves no folder.
  io::ensure_writable_directory((base / "new" / "deeper").string());
  CHECK(fs::exists(base / "new"));
  CHECK(!fs::exists(base / "new" / "deeper"));
  fs::remove_all(base);
}

namespace {
std::string file_error_of(const std::string& path) {
  return message_of<InvalidArgument>([&] { io::load_task_file(path); });
}
}  // namespace

TEST_CASE("OnlyASmallRegularFileIsATaskFile") {
  // A directory was read as an empty file (the default task ran, exit 0); a FIFO blocked forever;
  // /dev/zero was read until memory ran out.
  const auto dir = std::filesystem::temp_directory_path() / ("finger_lq_cfg_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  CHECK(has(file_error_of(dir.string()), "is not a regular file (a directory)"));
  const auto fifo = dir / "fifo.yaml";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(has(file_error_of(fifo.string()), "is not a regular file (a FIFO)"));  // returns: opened without blocking
  CHECK(has(file_error_of("/dev/zero"), "is not a regular file (a device)"));
  CHECK(has(file_error_of((dir / "missing.yaml").string()), "cannot read file"));
  const auto big = dir / "big.yaml";
  {
    std::ofstream out(big);
    out << "# " << std::string(static_cast<std::size_t>(io::kMaxTaskFileBytes), 'x') << "\n";
  }
  CHECK(has(file_error_of(big.string()), "a task file may have at most"));
  const auto ok = dir / "ok.yaml";
  {
    std::ofstream out(ok);
    out << "timing: {t_switch: 0.3}\n";
  }
  CHECK(io::load_task_file(ok.string()).t_switch == 0.3);
  // A newline in a path is shown escaped: the message stays one line.
  CHECK(file_error_of((dir / "a\nb.yaml").string()).find('\n') == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("YamlThatOtherReadersTakeDifferentlyIsRejected") {
  // yaml-cpp kept the first of two equal keys, PyYAML keeps the last: refuse both readings.
  CHECK(has(error_of("timing: {t_switch: 0.3, t_switch: 0.2}\n"), "timing.t_switch: given twice"));
  CHECK(has(error_of("timing: {t_switch: 0.3}\ntiming: {t_final: 0.7}\n"), "timing: given twice"));
  // A second document was ignored.
  CHECK(
      has(error_of("timing: {t_switch: 0.3}\n---\ntiming: {t_switch: 0.2}\n"), "expected one YAML document, got more"));
  // yaml-cpp's LoadAll never ended on this one (document after document until memory ran out).
  CHECK(has(error_of(","), "config task.yaml"));
  // Explicit tags were ignored.
  CHECK(has(error_of("timing: {t_switch: !!str 0.3}\n"), "explicit YAML tags are not supported"));
  CHECK(has(error_of("timing: !custom {t_switch: 0.3}\n"), "explicit YAML tags are not supported"));
  // An alias bomb stops at the node budget instead of expanding.
  std::string bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n";
  for (char c = 'b'; c <= 'i'; ++c)
    bomb += std::string(1, c) + ": &" + c + " [*" + char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) + ", *" +
            char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) +
            ", *" + char(c - 1) + ", *" + char(c - 1) + "]\n";
  CHECK(has(error_of(bomb), "more than 100000 nodes"));
  // Deep nesting is refused before the checks recurse through it (the fuzzer overflowed the stack).
  CHECK(has(error_of("timing: " + std::string(3000, '[') + std::string(3000, ']') + "\n"), "config task.yaml"));
  // One document with an explicit start marker is still one document.
  CHECK(io::load_task_yaml("---\ntiming: {t_switch: 0.3}\n", "task.yaml").t_switch == 0.3);
}

TEST_CASE("AHugeBadValueIsNotEchoedWhole") {
  // A 10 MB bad value was echoed whole in the one-line message.
  const std::string value(1'000'000, 'x');
  const std::string message = error_of("surface: {contact: " + value + "}\n");
  CHECK(has(message, "surface.contact"));
  CHECK(message.size() < 1000);
  CHECK(has(message, "bytes ...]"));
}

TEST_CASE("MessagesNameTheKeyTheUserWrote") {
  // A list of the wrong length is measured against model.lengths and named by its key.
  CHECK(has(error_of("model: {lengths: [0.06, 0.06]}\n"), "model.masses must have size 2, got 3"));
  CHECK(has(error_of("model: {lengths: [0.06, 0.06]}\n"), "model.lengths has 2 entries"));
  // A normal whose length overflows is named as such, not as a start "through the surface".
  CHECK(has(error_of("surface: {normal: [1.0e200, 0]}\n"), "surface.normal must be a direction of moderate length"));
  // At rest unless thetadot_deg_s is given, for any n, as the schema says.
  const TaskConfig five = io::load_task_yaml(
      "model: {preset: uniform, n: 5}\nstart: {theta_deg: [80, 30, 20, 20, 10]}\n"
      "contact_phase: {theta0_deg: [60, 30, 20, 20, 10], project_theta0: true}\n",
      "task.yaml");
  CHECK(five.thetadot_start == VecX::Zero(5));
  // A weight that the finger scaling (design.weights: finger_scaled) takes out of range is named by its key,
  // and the message says how to use it as given: a finger 1/100 of the paper's (inertia 1e-10 of it) puts
  // free_phase.r = 1e-4 at 1e16.
  const std::string tiny = "model: {lengths: [0.0006, 0.0006, 0.0005], masses: [5.0e-8, 5.0e-8, 3.0e-8]}\n";
  CHECK(has(error_of(tiny), "free_phase.r scaled to this finger (design.weights: finger_scaled) must be 0 or lie in"));
  CHECK(has(error_of(tiny), "design.weights: absolute uses the value as given"));
  CHECK_NOTHROW(io::load_task_yaml(tiny + "design: {weights: absolute}\n"));
}

TEST_CASE("TheForceReferenceIsAlsoAVector") {
  // contact_phase.force_vector_N [lambda_n, lambda_t]: the reference itself; it sets the magnitude (lambda_ref) and
  // the angle (force_angle_deg) that the file does not give, and those it does give must agree with it.
  const std::string mu = "surface: {friction: 0.8}\n";
  const TaskConfig v = io::load_task_yaml(mu + "contact_phase: {force_vector_N: [0.12, 0.09]}\n", "task.yaml");
  REQUIRE(v.force_vector.has_value());
  CHECK(v.force_target() == Vec2(0.12, 0.09));  // the vector as given, to the bit
  // |(0.12, 0.09)| = 0.15 and atan2(0.09, 0.12) = 36.8699 deg, each to a few ulp of the sqrt and atan2 of the
  // doubles 0.12 and 0.09 (1e-15 is ten times that).
  REQUIRE(v.lambda_ref.has_value());
  CHECK(std::abs(*v.lambda_ref - 0.15) <= 1e-15);
  CHECK(std::abs(v.force_angle - std::atan2(0.09, 0.12)) <= 1e-15);
  // Given alongside and agreeing (the magnitude and angle as write_task_yaml writes them): accepted, and the file
  // written reads back to the same config.
  const TaskConfig again = io::load_task_yaml(io::write_task_yaml(v), "task.yaml");
  CHECK(again.force_vector == v.force_vector);
  CHECK(again.lambda_ref == v.lambda_ref);
  CHECK(again.force_angle == v.force_angle);
  // Disagreeing with either, refused naming the vector.
  const auto field_of = [](const std::string& text) {
    try {
      io::load_task_yaml(text, "task.yaml");
    } catch (const InvalidArgument& e) {
      return e.field();
    }
    return std::string();
  };
  CHECK(field_of(mu + "contact_phase: {force_vector_N: [0.12, 0.09], lambda_ref: 0.1}\n") ==
        "contact_phase.force_vector_N");
  CHECK(field_of(mu + "contact_phase: {force_vector_N: [0.12, 0.09], force_angle_deg: 20}\n") ==
        "contact_phase.force_vector_N");
  CHECK(field_of(mu + "contact_phase: {force_vector_N: [0.12, 0.09], lambda_ref: null}\n") ==
        "contact_phase.force_vector_N");
  CHECK(field_of(mu + "contact_phase: {force_vector_N: [0.12, 0.09], lambda_ref: 0.15}\n").empty());
  CHECK(field_of(mu + "contact_phase: {force_vector_N: [-0.1, 0]}\n") == "contact_phase.force_vector_N");  // pulls
  CHECK(field_of(mu + "contact_phase: {force_vector_N: [0.1, 0, 0]}\n") == "contact_phase.force_vector_N");
  // A tangential force on the frictionless line: named by the angle key, as for the angle form.
  CHECK(field_of("contact_phase: {force_vector_N: [0.1, 0.02]}\n") == "contact_phase.force_angle_deg");
  // The normal-only vector on the frictionless line is the magnitude form (the paper's lambda_ref = 0.1).
  const TaskConfig n = io::load_task_yaml("contact_phase: {force_vector_N: [0.1, 0]}\n", "task.yaml");
  CHECK(n.lambda_ref == TaskConfig::paper().lambda_ref);
  CHECK(n.force_angle == 0);
  // null: the magnitude and angle form (the default).
  CHECK(!io::load_task_yaml(mu + "contact_phase: {force_vector_N: null}\n", "task.yaml").force_vector.has_value());
}
