// `vibrotriax plot DIR`: the figures of a run or sweep directory, made by
// scripts/plot.py (matplotlib and h5py), which this command finds and execs.
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/python_scripts.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

namespace {

struct PlotArgs {
  std::string dir;
  std::string novib;
};

int plot(const PlotArgs& args) {
  const char* override_path = std::getenv("VIBROTRIAX_PLOT_SCRIPT");
  const std::string script = override_path != nullptr ? override_path : find_script("plot.py");
  if (script.empty()) {
    fmt::print(stderr,
               "error: cannot find scripts/plot.py next to this binary or in its source tree; "
               "set VIBROTRIAX_PLOT_SCRIPT to its path\n");
    return 2;
  }
  const std::string python = find_python();
  if (python.empty()) {
    fmt::print(stderr, "error: {}\n", python_missing_message());
    return 2;
  }
  std::vector<std::string> argv_text = {python, script, args.dir};
  if (!args.novib.empty()) argv_text.insert(argv_text.end(), {"--novib", args.novib});
  std::vector<char*> argv;
  argv.reserve(argv_text.size() + 1);
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::execvp(argv[0], argv.data());
  fmt::print(stderr, "error: cannot run {}: {}\n", python, std::strerror(errno));
  return 2;
}

}  // namespace

Command add_plot_command(CLI::App& app) {
  auto args = std::make_shared<PlotArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plot", "Figures (PNG and SVG in DIR/figures) of a run or sweep directory, by scripts/plot.py");
  cmd->add_option("dir", args->dir, "A run directory (results.h5) or a sweep directory (sweep.h5)")
      ->required();
  cmd->add_option("--novib", args->novib,
                  "A run without vibration of the same packing, for the curves without vibration");
  return {cmd, [args] { return plot(*args); }};
}

}  // namespace vt::cli
