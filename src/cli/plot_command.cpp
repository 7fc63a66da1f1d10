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

namespace vt::cli {

namespace fs = std::filesystem;

namespace {

struct PlotArgs {
  std::string dir;
  std::string novib;
};

// Next to the binary in a build or install tree, or in the source tree this
// file was compiled from; VIBROTRIAX_PLOT_SCRIPT overrides.
std::string find_script() {
  if (const char* path = std::getenv("VIBROTRIAX_PLOT_SCRIPT")) return path;
  std::error_code ec;
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  const fs::path source_dir = fs::path(__FILE__).parent_path().parent_path().parent_path();
  for (const fs::path& candidate :
       {exe_dir / ".." / "scripts" / "plot.py", exe_dir / ".." / "share" / "vibrotriax" / "plot.py",
        source_dir / "scripts" / "plot.py"})
    if (fs::is_regular_file(candidate, ec)) return candidate.lexically_normal().string();
  return "";
}

// The system's python3 first (where Debian's python3-matplotlib and
// python3-h5py live), then whichever python3 is first on PATH.
std::string find_python() {
  for (const char* python : {"/usr/bin/python3", "python3"}) {
    const std::string probe =
        fmt::format("{} -c 'import matplotlib, h5py, numpy' >/dev/null 2>&1", python);
    if (std::system(probe.c_str()) == 0) return python;
  }
  return "";
}

int plot(const PlotArgs& args) {
  const std::string script = find_script();
  if (script.empty()) {
    fmt::print(stderr,
               "error: cannot find scripts/plot.py next to this binary or in its source tree; "
               "set VIBROTRIAX_PLOT_SCRIPT to its path\n");
    return 2;
  }
  const std::string python = find_python();
  if (python.empty()) {
    fmt::print(stderr,
               "error: no python3 with matplotlib, h5py and numpy (tried /usr/bin/python3 and "
               "python3 on PATH). Install them: on Debian/Ubuntu `apt-get install python3 "
               "python3-matplotlib python3-h5py python3-numpy` (or scripts/install-deps.sh), "
               "elsewhere `python3 -m pip install matplotlib h5py numpy`\n");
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
