#include "plot_subprocess.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

extern char** environ;

namespace finger_lq::cli {

std::string plot_interpreter() {
  if (const char* env = std::getenv("FINGER_LQ_PYTHON"); env && *env) return env;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto sibling = self.parent_path() / "python3";
    if (std::filesystem::exists(sibling, ec)) return sibling.string();
  }
  return "python3";
}

std::string run_plot(const std::string& dir, bool gif, bool quiet) {
  const std::string python = plot_interpreter();
  // The folder after "--": a folder named like an option (--out=-h) is still a folder, not a flag.
  std::vector<std::string> args = {python, "-m", "finger_lq", "plot"};
  if (gif) args.push_back("--gif");
  args.push_back("--");
  args.push_back(dir);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    return "--plot: cannot run " + python + " (" + std::strerror(rc) +
           "); set FINGER_LQ_PYTHON to an interpreter with finger_lq installed";
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return std::string("--plot: waiting for the plotter failed: ") + std::strerror(errno);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  if (WIFEXITED(status))
    return "--plot: " + python + " -m finger_lq plot exited with " + std::to_string(WEXITSTATUS(status)) +
           " (is finger_lq installed for it, with matplotlib?); the results are written";
  return "--plot: the plotter was killed by signal " + std::to_string(WTERMSIG(status)) + "; the results are written";
}

}  // namespace finger_lq::cli
