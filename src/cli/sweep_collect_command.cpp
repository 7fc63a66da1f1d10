// `vibrotriax sweep-collect DIR`: merges the finished cases of a sweep (run
// by job-array tasks, say) into DIR/sweep.csv and DIR/sweep.h5 and names
// the missing ones.
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "study/sweep_collect.hpp"

namespace vt::cli {

namespace {

int collect(const std::string& dir) {
  SweepCollection collection;
  try {
    collection = collect_sweep(dir);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  fmt::print("{} of {} cases collected into {}/sweep.csv and {}/sweep.h5\n",
             collection.rows.size(), collection.cases, dir, dir);
  for (const std::string& missing : collection.missing) fmt::print(stderr, "missing: {}\n", missing);
  if (!collection.missing.empty())
    fmt::print(stderr, "{} case{} missing: run their tasks again (`vibrotriax sweep SWEEP.toml "
                       "--out {} --case K`)\n",
               collection.missing.size(), collection.missing.size() == 1 ? "" : "s", dir);
  return collection.missing.empty() ? 0 : 1;
}

}  // namespace

Command add_sweep_collect_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "sweep-collect", "Merge a sweep's finished cases into sweep.csv/sweep.h5; list missing ones");
  cmd->add_option("dir", *dir, "The sweep directory (--out of `vibrotriax sweep`)")->required();
  return {cmd, [dir] { return collect(*dir); }};
}

}  // namespace vt::cli
