#pragma once
//! Output files written whole or not at all: the content goes to a temporary file in the same
//! folder, is flushed, and is renamed over the target (rename is atomic within a file system).
#include <string>

namespace finger_lq::io {

//! How write_file_atomic makes its temporary: an unnamed O_TMPFILE inode where the file system has
//! it (Auto), or a named one always (Named: what a file system without O_TMPFILE gets; the tests
//! take this path on purpose).
enum class TemporaryKind { Auto, Named };

//! Writes `content` to `path` atomically. Throws std::runtime_error naming the path on failure,
//! leaving no partial file behind. A named temporary is ".<name>.<16 random hex digits>.tmp",
//! created with O_EXCL | O_NOFOLLOW (a planted file or symlink at a guessed name is never written
//! through) and removed on failure.
void write_file_atomic(const std::string& path, const std::string& content, TemporaryKind kind = TemporaryKind::Auto);

//! Checks that a file can be created in `dir` (an unnamed O_TMPFILE probe, else a random-named one
//! removed at once). Throws std::runtime_error "<what> is not writable: <reason>" otherwise.
void probe_writable(const std::string& dir, const std::string& what);

}  // namespace finger_lq::io
