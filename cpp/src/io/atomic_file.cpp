#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <system_error>

namespace finger_lq::io {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& why) {
  throw std::runtime_error("cannot write '" + path + "': " + why);
}

std::string parent_of(const std::string& path) {
  const std::string parent = std::filesystem::path(path).parent_path().string();
  return parent.empty() ? "." : parent;
}

void write_all(int fd, const std::string& content, const std::string& path) {
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t w = ::write(fd, content.data() + done, content.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      fail(path, why);
    }
    done += static_cast<std::size_t>(w);
  }
}

//! ".<name>.<16 random hex digits>.tmp" beside `path`: not guessable, so nothing can be planted there.
std::string random_temporary(const std::string& path) {
  static thread_local std::mt19937_64 gen{std::random_device{}()};
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(gen()));
  return parent_of(path) + "/." + std::filesystem::path(path).filename().string() + "." + hex + ".tmp";
}

//! Opens a new named temporary for `path` (O_EXCL | O_NOFOLLOW); sets `tmp` to its name.
int open_named_temporary(const std::string& path, std::string& tmp) {
  for (int attempt = 0; attempt < 16; ++attempt) {
    tmp = random_temporary(path);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

}  // namespace

// A process killed at any instant must leave either the old file, or the whole new one, and no
// partial file beside it. With O_TMPFILE the data goes to an unnamed inode that a kill simply
// frees; it gets a name only once complete and flushed. A new file is linked straight under its
// own name (one atomic step, so no temporary name ever exists). Replacing an existing file needs a
// rename, since linkat cannot replace: the inode is linked under a random hidden name and renamed
// over the target. Where the file system has no O_TMPFILE (or with TemporaryKind::Named), the
// random hidden temporary is named from the start, and removed on any failure; a kill during the
// write can leave it behind, never a partial <name>. (Output folders are written through a private
// staging folder, output_folder.hpp, which the next run clears.)
void write_file_atomic(const std::string& path, const std::string& content, TemporaryKind kind) {
  std::string tmp;
  int fd = kind == TemporaryKind::Auto ? ::open(parent_of(path).c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644) : -1;
  const bool unnamed = fd >= 0;
  if (!unnamed) fd = open_named_temporary(path, tmp);
  if (fd < 0) fail(path, std::strerror(errno));
  try {
    write_all(fd, content, path);
  } catch (...) {
    if (!unnamed) ::unlink(tmp.c_str());
    throw;
  }
  if (::fsync(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    if (!unnamed) ::unlink(tmp.c_str());
    fail(path, why);
  }
  if (unnamed) {
    const std::string proc = "/proc/self/fd/" + std::to_string(fd);
    if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, path.c_str(), AT_SYMLINK_FOLLOW) == 0) {
      // A new file: complete and flushed, it appeared under its name in one step.
      if (::close(fd) != 0) {
        const std::string why = std::strerror(errno);
        ::unlink(path.c_str());
        fail(path, why);
      }
      return;
    }
    if (errno != EEXIST) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      fail(path, why);
    }
    int linked = -1;
    for (int attempt = 0; attempt < 16 && linked != 0; ++attempt) {
      tmp = random_temporary(path);
      linked = ::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW);
      if (linked != 0 && errno != EEXIST) break;
    }
    if (linked != 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      fail(path, why);
    }
  }
  if (::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    fail(path, why);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    fail(path, why);
  }
}

void probe_writable(const std::string& dir, const std::string& what) {
  // O_TMPFILE: the probe never has a name, so a kill here leaves nothing behind either.
  int fd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
  if (fd < 0 && (errno == EOPNOTSUPP || errno == EISDIR || errno == EINVAL)) {
    std::string probe;
    fd = open_named_temporary(dir + "/probe", probe);
    if (fd >= 0) ::unlink(probe.c_str());
  }
  if (fd < 0) throw std::runtime_error(what + " is not writable: " + std::strerror(errno));
  ::close(fd);
}

}  // namespace finger_lq::io
