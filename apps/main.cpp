// finger_lq: the command-line front end of the tapping task.
//
//   finger_lq --config task.yaml [--out DIR] [--quiet] [--plot [--gif]]
//   finger_lq --schema            (every task-file key, its unit and default)
//   finger_lq --config task.yaml --describe   (the finger at its contact posture: tip, J, M)
//
// Exit codes: 0 the tap succeeded; 2 bad config or arguments; 3 a solver did not converge or the
// tap did not succeed (no touchdown, the force or posture not held, pulling: summary.json
// "outcome"; results still written); 1 anything else (e.g. an output file that cannot be written). Errors are one line
// on stderr; output files are written whole or not at all.
#include <CLI/CLI.hpp>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <system_error>

#include "finger_lq/errors.hpp"
#include "finger_lq/task.hpp"
#include "finger_lq/version.hpp"
#include "io/describe.hpp"
#include "io/output_folder.hpp"
#include "io/task_output.hpp"
#include "io/task_yaml.hpp"
#include "plot_subprocess.hpp"

namespace {

int fail(int code, const std::string& message) {
  std::cerr << "finger_lq: " << message << "\n";
  return code;
}

//! `value` printed with `format`, or "n/a" where it is not finite: a run that never touched down or ended early
//! has no contact time, impulse or final force, and "nan" would read like a measurement.
std::string number(double value, const char* format) {
  if (!std::isfinite(value)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  return buf;
}

void print_summary(const finger_lq::TaskResult& r, const std::string& out_dir) {
  const auto& s = r.summary;
  std::printf("free phase (iLQR): %s after %d iterations, cost %.6g\n", to_string(s.ilqr_status), s.ilqr_iterations,
              s.ilqr_cost);
  std::printf("contact design: theta0 = (%.4f, %.4f, %.4f%s) deg %s, reduced state %d, horizon %d steps\n",
              s.theta0_used[0] * 180 / M_PI, s.theta0_used.size() > 1 ? s.theta0_used[1] * 180 / M_PI : 0.0,
              s.theta0_used.size() > 2 ? s.theta0_used[2] * 180 / M_PI : 0.0, s.theta0_used.size() > 3 ? ", ..." : "",
              to_string(s.theta0_source), s.reduced_dim, s.contact_horizon_steps);
  std::printf("contact loop: spectral radius %.6f on the exact linear model (%s design)\n", s.loop_spectral_radius,
              to_string(r.config.contact_discretisation));
  if (!s.loop_stable())
    std::printf(
        "WARNING: the contact design's closed loop is unstable on the linear model (spectral radius %.6f >= 1)\n",
        s.loop_spectral_radius);
  std::printf("simulation: %s; contact at %s s, impulse %s N s\n", to_string(s.sim_status),
              number(s.contact_time, "%.6f").c_str(), number(s.impact_impulse, "%.4g").c_str());
  std::printf("final: lambda %s N (peak %s N), posture error %s deg, torque jump at switch %s N m\n",
              number(s.final_lambda, "%.6f").c_str(), number(s.peak_lambda, "%.6f").c_str(),
              number(s.final_posture_error_deg, "%.4g").c_str(), number(s.torque_jump_at_switch, "%.4g").c_str());
  if (s.pulling_samples > 0)
    std::printf("WARNING: the fingertip pulled on the surface (lambda < 0) in %d samples from t = %.4f s\n",
                s.pulling_samples, s.first_pull_time);
  std::printf("tap: %s\n", s.outcome.succeeded()
                               ? "succeeded (touched down, held the force and the posture, never pulled)"
                               : ("did not succeed: " + s.outcome.failure()).c_str());
  if (r.config.free_replan_every > 0)
    std::printf("free-phase MPC: %d re-plans every %d periods (at most %d iteration(s) each, %d in all, %d failed); "
                "re-plan time p50 %s us, p99 %s us, max %s us against the %s us control period\n",
                s.mpc_replans, r.config.free_replan_every, r.config.free_replan_iterations,
                s.mpc_replan_iterations, s.mpc_failed_replans, number(s.time_replan_p50_s * 1e6, "%.1f").c_str(),
                number(s.time_replan_p99_s * 1e6, "%.1f").c_str(), number(s.time_replan_max_s * 1e6, "%.1f").c_str(),
                number(r.config.dt * 1e6, "%.0f").c_str());
  std::printf("time: %.1f ms (design %.1f, iLQR %.1f, simulation %.1f)\n", s.time_total_s * 1e3, s.time_design_s * 1e3,
              s.time_ilqr_s * 1e3, s.time_simulation_s * 1e3);
  std::printf("wrote %s/series.csv, ilqr_trace.csv, summary.json, task.yaml, timings.json\n", out_dir.c_str());
  std::fflush(stdout);  // before a --plot child writes to the same stream
}

//! Whether `config` is a file inside the folder `out_dir` (which a run replaces as a whole).
bool config_inside(const std::string& config, const std::string& out_dir) {
  std::error_code ec;
  const std::filesystem::path cfg = std::filesystem::weakly_canonical(config, ec);
  if (ec) return false;
  const std::filesystem::path out = std::filesystem::weakly_canonical(out_dir, ec);
  if (ec) return false;
  return cfg.parent_path() == out;
}

//! Standard output took every byte (a full disk or a closed pipe is an error, not a success).
bool stdout_ok() { return std::fflush(stdout) == 0 && !std::ferror(stdout); }

}  // namespace

int main(int argc, char** argv) {
  // A closed pipe on stdout (finger_lq ... | head) is a write error to report, not a SIGPIPE death
  // that turns exit status 3 into 141.
  std::signal(SIGPIPE, SIG_IGN);
  CLI::App app{"finger_lq: optimal control of a fingertip's transition from free motion to contact force"};
  std::string config, out_dir = "out";
  bool quiet = false, schema = false, describe = false, plot = false, gif = false;
  app.add_option("--config", config, "task file (YAML); `--schema` lists its keys");
  app.add_option("--out", out_dir, "output folder (created if needed)")->capture_default_str();
  app.add_flag("--quiet", quiet, "print nothing but errors");
  app.add_flag("--plot", plot, "also draw the figures (PNG) next to the CSV: runs python3 -m finger_lq plot DIR");
  app.add_flag("--gif", gif, "with --plot: also write an animation of the tap (tap.gif)");
  app.add_flag("--schema", schema, "print every task-file key with its unit and default, and exit");
  app.add_flag("--describe", describe, "print the finger at its contact posture (tip, J, M) and exit");
  app.set_version_flag("--version", std::string(finger_lq::version));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    return fail(2, e.what());
  }
  if (schema) {
    finger_lq::io::write_task_schema(std::cout);
    std::cout.flush();
    if (!std::cout || !stdout_ok()) return fail(1, "cannot write the schema to standard output");
    return 0;
  }
  if (config.empty()) return fail(2, "--config is required (try --help)");
  if (gif && !plot) return fail(2, "--gif needs --plot");
  finger_lq::TaskConfig cfg;
  try {
    cfg = finger_lq::io::load_task_file(config);
  } catch (const std::exception& e) {
    return fail(2, e.what());
  }
  if (describe) {
    finger_lq::io::describe_posture(std::cout, cfg.chain, cfg.theta0);
    std::cout.flush();
    if (!std::cout || !stdout_ok()) return fail(1, "cannot write the description to standard output");
    return 0;
  }
  if (config_inside(config, out_dir))
    return fail(2, "--config " + config + " lies in the output folder --out " + out_dir +
                       ", which a run replaces as a whole; choose another --out");
  try {
    finger_lq::io::ensure_writable_directory(out_dir);  // fail before the work, not after
    std::string last_stage;  // a stage reports many times (each iLQR iteration): one line per stage
    const auto progress = [&](const std::string& stage, double f) {
      if (quiet || stage == last_stage) return;
      last_stage = stage;
      std::fprintf(stderr, "[%3.0f%%] %s\n", 100 * f, stage.c_str());
    };
    const finger_lq::TaskResult result = finger_lq::run_task(cfg, progress);
    finger_lq::io::write_task_outputs(result, out_dir);
    if (!quiet) print_summary(result, out_dir);
    if (plot) {
      const std::string failure = finger_lq::cli::run_plot(out_dir, gif, quiet);
      if (!failure.empty()) return fail(1, failure);
    }
    // The results are written; the exit status says what the user cares about, and a summary that did
    // not reach standard output (a full disk, a closed pipe) is not a success.
    const bool printed = quiet || stdout_ok();
    if (!result.summary.ilqr_converged())
      return fail(3, "the free-phase iLQR did not converge (" + std::string(to_string(result.summary.ilqr_status)) +
                         "); results written");
    if (result.summary.sim_status != finger_lq::SimStatus::Ok)
      return fail(3, "the simulation stopped early (" + std::string(to_string(result.summary.sim_status)) +
                         "); results written");
    if (!result.summary.outcome.succeeded())
      return fail(3, "the tap did not succeed: " + result.summary.outcome.failure() +
                         " (summary.json \"outcome\"); results written");
    if (!printed) return fail(1, "cannot write the summary to standard output; results written");
  } catch (const finger_lq::InvalidArgument& e) {
    return fail(2, e.what());
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
  return 0;
}
