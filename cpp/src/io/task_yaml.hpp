#pragma once
//! Task files: YAML in (yaml-cpp), TaskConfig out, with every key checked against the schema.
#include <ostream>
#include <string>

#include "finger_lq/task_config.hpp"

namespace finger_lq::io {

//! Parses a task file. Throws InvalidArgument with one line naming the file, line and column
//! and the key: malformed YAML, an unknown key (with a did-you-mean), a wrong type or size.
//! Keys not given keep TaskConfig::defaults()' values (the paper task with the any-finger contact design). The result is validated.
//! The file must be a regular file (not a directory, FIFO or device) of at most kMaxTaskFileBytes,
//! holding one YAML document without explicit tags or repeated keys.
TaskConfig load_task_file(const std::string& path);
//! The largest task file accepted [bytes]: a full task file is ~2 KB.
constexpr long kMaxTaskFileBytes = 1L << 20;
//! The same from YAML text (`source` names it in messages).
TaskConfig load_task_yaml(const std::string& text, const std::string& source = "<string>");

//! The config as a task file with every key of the schema (the YAML of the run, written beside its
//! results as task.yaml). Each number is the shortest decimal that reads back exactly, so loading the
//! text gives the same config; a `_deg` value is the shortest whose conversion gives the radians back
//! exactly, where one exists (otherwise 17 digits, and the radians may differ by an ulp).
std::string write_task_yaml(const TaskConfig& config);

//! Writes the schema (every key, its unit, its default, what it means) as a Markdown table.
void write_task_schema(std::ostream& os);

}  // namespace finger_lq::io
