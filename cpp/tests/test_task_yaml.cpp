// The task-file loader: the shipped configs load, defaults equal TaskConfig::paper(), and each
// kind of bad input gives one clear InvalidArgument naming the place and the key.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "io/atomic_file.hpp"
#include "io/task_yaml.hpp"
#include "test_utils.hpp"

using namespace finger_lq;

namespace {
std::string error_of(const std::string& yaml) {
  try {
    io::load_task_yaml(yaml, "task.yaml");
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "no error";
}
bool has(const std::string& s, const std::string& part) {
  const bool ok = s.find(part) != std::string::npos;
  if (!ok) MESSAGE("message was: " << s);
  return ok;
}
}  // namespace

TEST_CASE("EmptyTaskIsThePaperTask") {
  const TaskConfig c = io::load_task_yaml("", "empty");
  const TaskConfig p = TaskConfig::paper();
  CHECK(c.theta_start == p.theta_start);
  CHECK(c.theta0 == p.theta0);
  CHECK(c.lambda_ref.has_value());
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
  CHECK(has(error_of("timing:\n  t_swich: 0.3\n"), "task.yaml:2:3: timing.t_swich: unknown key (did you mean 't_switch'?)"));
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
  CHECK(has(error_of("model: {n: 4}\n"), "model.n: is only for model.preset: uniform"));
}

TEST_CASE("SwitchOutsideTheTaskAndStartThroughTheSurfaceAreRejected") {
  CHECK(has(error_of("timing: {t_switch: 0.55}\n"), "timing.t_switch must lie in [0, t_contact]"));
  CHECK(has(error_of("timing: {t_switch: -0.1}\n"), "timing.t_switch must lie in [0, t_contact]"));
  CHECK(has(error_of("start: {theta_deg: [60, 30, 30]}\n"), "start.theta_deg puts the fingertip on or through the surface"));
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
  CHECK(error_of("timing: {dt: 0.001, t_contact: 0.001, t_switch: 0, t_final: 0.002}\n") == "no error");  // 1 + 1 steps: fine
}

// Regression (found by the fuzzer, cpp/tests/fuzz/corpus/regression_complex_key.yaml): a list or a map
// used as a key ("? [a, b]") made as<std::string>() throw yaml-cpp's TypedBadConversion, an
// undocumented exception type, out of the loader.
TEST_CASE("NonScalarKeyIsAnInvalidArgumentNotAYamlCppException") {
  CHECK(has(error_of("start:\n? theta_deg: [20, 1]\n  g: 1\n"), "expected a key name, got a list or a mapping as a key"));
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
  CHECK(has(error_of("start: {theta_deg: [1, 2, x]}\n"), "config task.yaml:1:27: start.theta_deg[2]: expected a number, got 'x'"));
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
  fs::remove_all(dir);
}
