// Python for reading the outputs as a user does (h5py), the suite's one
// runner: always /usr/bin/python3, Debian's, which has h5py and numpy.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "files.hpp"

namespace vt_test {

inline std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Whether /usr/bin/python3 can import `modules` ("h5py, numpy").
inline bool python_has(const std::string& modules) {
  const std::string command = "/usr/bin/python3 -c 'import " + modules + "' >/dev/null 2>&1";
  return std::system(command.c_str()) == 0;
}

// Runs `script` (written to check.py in `dir`, which avoids shell quoting)
// with `args`, and returns what it printed, stderr included so that a
// traceback shows in a failed comparison, then "[exit status N]" if it
// failed.
inline std::string run_python(const std::filesystem::path& dir, const std::string& script,
                              const std::vector<std::string>& args = {}) {
  const std::filesystem::path script_path = dir / "check.py", output_path = dir / "check.txt";
  write_file(script_path, script);
  std::string command = "/usr/bin/python3 " + shell_quote(script_path.string());
  for (const std::string& arg : args) command.append(" ").append(shell_quote(arg));
  command.append(" >").append(shell_quote(output_path.string())).append(" 2>&1");
  const int status = std::system(command.c_str());
  return read_file(output_path) +
         (status == 0 ? "" : "[exit status " + std::to_string(status) + "]");
}

}  // namespace vt_test
