#pragma once
//! A run's output folder written as one set: whole or not at all, and one run at a time.
//!
//! The files are written into a staging folder beside the target (".<name>.finger_lq-staging", owned
//! by the user, held with an exclusive flock), flushed, and the staging folder then takes the target's
//! place in one rename (a new target), or is exchanged with it (renameat2 RENAME_EXCHANGE: an
//! existing target, whose old set is then removed). A reader, a kill or a full disk at any instant
//! sees the old set or the new one, never a mix; a second run writing the same folder at the same time
//! is told so. A killed run can leave its hidden staging folder; the next run to that folder clears it.
//!
//! A target that already exists must hold only what runs write (the result files, the figures of
//! --plot): a folder with other files in it (`--out .`, `--out ~`) is refused rather than replaced.
#include <string>
#include <utility>
#include <vector>

namespace finger_lq::io {

//! Whether `name` is a file a run or --plot writes into its output folder (so a folder holding only
//! such names may be replaced by a new run's).
bool is_output_name(const std::string& name);

//! Checks, before any work, that `dir` can receive a run's output: its parent exists or can be
//! created and is writable, and `dir` is absent, or a directory holding only output names. Creates
//! nothing but missing parents. Throws std::runtime_error naming the folder and the reason.
void ensure_writable_directory(const std::string& dir);

//! Writes `files` (name, content) into `dir` as one set (see above); returns the paths written.
//! Throws std::runtime_error naming the folder and the reason, leaving the old set (or nothing) in place.
std::vector<std::string> write_folder_atomic(const std::string& dir,
                                             const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace finger_lq::io
