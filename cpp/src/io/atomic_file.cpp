#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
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

}  // namespace

// A process killed at any instant must leave either the old file, or the whole new one, and no
// partial file beside it. With O_TMPFILE the data goes to an unnamed inode that a kill simply
// frees; it gets a name only once complete and flushed. A new file is linked straight under its
// own name (one atomic step, so no temporary name ever exists: in a fresh output folder a kill
// leaves nothing else behind). Replacing an existing file needs a rename, since linkat cannot
// replace: the inode is linked as a hidden ".<name>.<pid>.tmp" and renamed over the target (a kill
// in the moment between the two leaves that complete hidden temporary; the CI's kill test once
// landed there, which is why a new file no longer takes this path). Where the file system has no
// O_TMPFILE, the hidden temporary is named from the start (a kill during the write can then leave
// a partial one behind, never a partial <name>).
void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string name = std::filesystem::path(path).filename().string();
  const std::string tmp = parent_of(path) + "/." + name + "." + std::to_string(::getpid()) + ".tmp";
  int fd = ::open(parent_of(path).c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
  const bool unnamed = fd >= 0;
  if (!unnamed) fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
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
    ::unlink(tmp.c_str());  // a stale temporary of an earlier process with this pid
    if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW) != 0) {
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

void ensure_writable_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("output directory '" + dir + "' is not writable: " + ec.message());
  if (!std::filesystem::is_directory(dir, ec))
    throw std::runtime_error("output directory '" + dir + "' is not a directory");
  // O_TMPFILE: the probe never has a name, so a kill here leaves nothing behind either.
  int fd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
  if (fd < 0 && (errno == EOPNOTSUPP || errno == EISDIR || errno == EINVAL)) {
    const std::string probe = dir + "/.finger_lq_probe." + std::to_string(::getpid());
    fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) ::unlink(probe.c_str());
  }
  if (fd < 0) throw std::runtime_error("output directory '" + dir + "' is not writable: " + std::strerror(errno));
  ::close(fd);
}

}  // namespace finger_lq::io
