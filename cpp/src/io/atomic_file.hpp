#pragma once
//! Output files written whole or not at all: the content goes to a temporary file in the same
//! folder, is flushed, and is renamed over the target (rename is atomic within a file system).
#include <string>

namespace finger_lq::io {

//! Writes `content` to `path` atomically. Throws std::runtime_error naming the path on failure,
//! leaving no partial file behind.
void write_file_atomic(const std::string& path, const std::string& content);

//! Creates `dir` (and parents) if needed and checks that a file can be created in it. Throws
//! std::runtime_error "output directory '<dir>' is not writable: <reason>" otherwise.
void ensure_writable_directory(const std::string& dir);

}  // namespace finger_lq::io
