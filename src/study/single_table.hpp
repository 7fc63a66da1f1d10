// A sweep file and a study file are each one TOML table, [sweep] or
// [study]: the file read and that table taken, with the errors named as
// every config error is (the file, and the line where there is one).
#pragma once

#include <string>

#include <toml++/toml.h>

namespace vt {

// The table [`name`] of the file at `path`, which may hold nothing else,
// parsed into `root` (which the table lives in: nodes keep their lines only
// there, copies lose them). Throws ConfigError: the file cannot be read or
// parsed, holds another table, or lacks this one.
const toml::table& read_single_table(const std::string& path, const std::string& name,
                                     toml::table& root);

}  // namespace vt
