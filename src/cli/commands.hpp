// The subcommands of the CLI, one file each. Exit codes: 0 success,
// 1 a run that failed (blow-up, no convergence, I/O), 2 bad input.
#pragma once

#include <string>
#include <vector>

namespace vt::cli {

struct RunArgs {
  std::string config;
  std::string out_dir = "out";
  bool force = false;
  int threads = 0;
  std::vector<std::string> overrides;
  bool dry_run = false;
  bool quiet = false;
};

int run_command(const RunArgs& args);
int info_command();

}  // namespace vt::cli
