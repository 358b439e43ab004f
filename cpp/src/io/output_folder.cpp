#include "io/output_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "io/atomic_file.hpp"

namespace finger_lq::io {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(const fs::path& dir, const std::string& why) {
  throw std::runtime_error("output directory '" + dir.string() + "' " + why);
}

//! The folder a run writes: `dir` with a symlink at its name followed (so that its target receives
//! the results rather than the link being replaced) and "." or ".." resolved, so that it has a
//! parent and a name of its own.
fs::path target_of(const std::string& dir) {
  if (dir.empty()) throw std::runtime_error("output directory: expected a folder name, got ''");
  std::error_code ec;
  fs::path p = fs::path(dir).lexically_normal();
  if (p.has_filename() == false && p.has_parent_path()) p = p.parent_path();  // "out/" -> "out"
  if (fs::is_symlink(p, ec)) {
    const fs::path resolved = fs::canonical(p, ec);
    if (ec) fail(p, "is a symlink that does not resolve: " + ec.message());
    return resolved;
  }
  const std::string name = p.filename().string();
  if (name.empty() || name == "." || name == "..") {
    const fs::path resolved = fs::weakly_canonical(p, ec);
    if (ec) fail(p, "cannot be resolved: " + ec.message());
    return resolved;
  }
  return p;
}

fs::path parent_of(const fs::path& target) { return target.has_parent_path() ? target.parent_path() : fs::path("."); }

fs::path staging_of(const fs::path& target) {
  return parent_of(target) / ("." + target.filename().string() + ".finger_lq-staging");
}

//! The existing target holds only output names (or does not exist). Hidden temporaries of an
//! earlier writer (".<name>.<random>.tmp", the plotter's ".<figure>.<pid>.tmp.png") count as output.
void check_replaceable(const fs::path& target) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  if (ec || !fs::exists(st)) return;
  if (!fs::is_directory(st)) fail(target, "exists and is not a directory");
  for (const auto& entry : fs::directory_iterator(target, ec)) {
    const std::string name = entry.path().filename().string();
    const auto ends_with = [&](const char* tail) {
      const std::size_t k = std::strlen(tail);
      return name.size() > k && name.compare(name.size() - k, k, tail) == 0;
    };
    const bool writers_temporary =
        name[0] == '.' && (ends_with(".tmp") || ends_with(".tmp.png") || ends_with(".tmp.gif"));
    if (!is_output_name(name) && !writers_temporary)
      fail(target, "holds files a run does not write (e.g. '" + entry.path().filename().string() +
                       "'); a run replaces its output folder as a whole: choose a new or empty folder");
  }
  if (ec) fail(target, "cannot be listed: " + ec.message());
}

void fsync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

//! The staging folder, created or taken over from a killed run, and locked (exclusive flock: a
//! second run writing the same folder finds it held). Returns the locked descriptor.
int open_staging(const fs::path& target, const fs::path& staging) {
  // The umask's permissions: the staging folder becomes the output folder.
  if (::mkdir(staging.c_str(), 0777) != 0 && errno != EEXIST)
    fail(target, std::string("is not writable: ") + std::strerror(errno));
  const int fd = ::open(staging.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) fail(target, "cannot be staged at '" + staging.string() + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || st.st_uid != ::geteuid()) {  // planted by another user: not ours to fill
    ::close(fd);
    fail(target, "cannot be staged: '" + staging.string() + "' belongs to another user");
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    fail(target, "is being written by another finger_lq run now (its staging folder '" + staging.string() +
                     "' is locked); wait for it or choose another folder");
  }
  // Left over from a killed run (or planted): emptied without following any link in it.
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(staging, ec)) fs::remove_all(entry.path(), ec);
  return fd;
}

//! The run's files written into its private, locked staging folder and flushed as a set: every file's
//! writeback is started as it is written (sync_file_range, a Linux hint), then each is fsync'ed. The
//! first fsync then commits one journal transaction holding every file's blocks, and the others find
//! theirs committed: about one disk flush for the set instead of one per file (the paper's task writes
//! five). No per-file atomicity is needed here: the folder becomes visible only whole, by the rename,
//! and a file a kill left half-written is cleared by the next run (open_staging).
void write_staged(const fs::path& staging, const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<int> fds;
  fds.reserve(files.size());
  struct CloseAll {
    std::vector<int>& fds;
    ~CloseAll() {
      for (const int fd : fds) ::close(fd);
    }
  } close_all{fds};
  const auto cannot_write = [](const fs::path& path, int err) {
    throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(err));
  };
  for (const auto& [name, content] : files) {
    const fs::path path = staging / name;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) cannot_write(path, errno);
    fds.push_back(fd);
    for (std::size_t done = 0; done < content.size();) {
      const ssize_t w = ::write(fd, content.data() + done, content.size() - done);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) cannot_write(path, errno);
      done += static_cast<std::size_t>(w);
    }
    ::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);  // a hint: its failure only costs time
  }
  for (std::size_t i = 0; i < fds.size(); ++i)
    if (::fsync(fds[i]) != 0) cannot_write(staging / files[i].first, errno);
}

}  // namespace

bool is_output_name(const std::string& name) {
  static const char* const names[] = {"series.csv", "ilqr_trace.csv", "summary.json",
                                      "task.yaml",  "timings.json",   "tap.gif"};
  for (const char* n : names)
    if (name == n) return true;
  return name.size() > 4 && name.compare(name.size() - 4, 4, ".png") == 0;  // the figures of --plot
}

namespace {
//! The pre-run checks of ensure_writable_directory; returns the resolved target (target_of).
fs::path checked_target(const std::string& dir) {
  const fs::path target = target_of(dir);
  const fs::path parent = parent_of(target);
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) fail(target, "is not writable: " + ec.message());
  if (!fs::is_directory(parent, ec)) fail(target, "is not writable: '" + parent.string() + "' is not a directory");
  check_replaceable(target);
  probe_writable(parent.string(), "output directory '" + target.string() + "'");
  return target;
}
}  // namespace

void ensure_writable_directory(const std::string& dir) { checked_target(dir); }

std::vector<std::string> write_folder_atomic(const std::string& dir,
                                             const std::vector<std::pair<std::string, std::string>>& files) {
  const fs::path target = checked_target(dir);
  const fs::path staging = staging_of(target);
  const int lock = open_staging(target, staging);
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }
  } unlock{lock};
  try {
    check_replaceable(target);  // again, now that no other run can write it
    write_staged(staging, files);
    fsync_dir(staging);
    const fs::path parent = parent_of(target);
    std::error_code ec;
    fs::path old_set;
    if (!fs::exists(fs::symlink_status(target, ec))) {
      if (std::rename(staging.c_str(), target.c_str()) != 0)
        fail(target, std::string("cannot be created: ") + std::strerror(errno));
    } else if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      old_set = staging;  // the old set, now under the staging name: removed once the new one is durable
    } else if (errno == EINVAL || errno == ENOSYS || errno == EOPNOTSUPP) {
      // No atomic exchange on this file system: move the old set aside, then the new one in. A
      // reader in between sees no folder, never a mix.
      const fs::path old = parent / ("." + target.filename().string() + ".finger_lq-old");
      fs::remove_all(old, ec);
      if (std::rename(target.c_str(), old.c_str()) != 0 || std::rename(staging.c_str(), target.c_str()) != 0)
        fail(target, std::string("cannot be replaced: ") + std::strerror(errno));
      fs::remove_all(old, ec);
    } else {
      fail(target, std::string("cannot be replaced: ") + std::strerror(errno));
    }
    fsync_dir(parent);
    // After the flush, so that removing the old set waits on no journal commit of ours. A crash
    // before it leaves the old set under the staging name, which the next run clears.
    if (!old_set.empty()) fs::remove_all(old_set, ec);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staging, ec);  // nothing of this run is left; the old set is untouched
    throw;
  }
  std::vector<std::string> written;
  for (const auto& f : files) written.push_back((target / f.first).string());
  return written;
}

}  // namespace finger_lq::io
