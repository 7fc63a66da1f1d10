// Small text outputs (summary.json, the case list, the XDMF index, CSV
// tables) written so that a reader sees the old file or the new one, never a
// torn one.
#pragma once

#include <string>

namespace vt {

// Writes to `path.tmp`, flushes and fsyncs it, renames it over `path`.
// Throws std::runtime_error naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& content);

}  // namespace vt
