#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <omp.h>

#include "cli/commands.hpp"
#include "vibrotriax/config.hpp"
#include "vibrotriax/experiment.hpp"
#include "vibrotriax/simulation.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

namespace {

struct RunArgs {
  std::string config;
  std::string out_dir = "out";
  bool force = false;
  int threads = 0;
  std::vector<std::string> overrides;
  bool dry_run = false;
  bool quiet = false;
};

int run(const RunArgs& args) {
  Config config;
  try {
    config = load_config(args.config, args.overrides);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  if (args.dry_run) {
    fmt::print("# resolved config of {}\n{}", args.config, describe(config));
    return 0;
  }
  if (args.threads > 0) omp_set_num_threads(args.threads);

  // Never overwrite an earlier run's results by accident.
  std::error_code ec;
  for (const char* name : {"results.h5", "summary.json"})
    if (fs::exists(fs::path(args.out_dir) / name) && !args.force) {
      fmt::print(stderr,
                 "error: {} already holds a run's results ({}); use --force to overwrite, or "
                 "another --out\n",
                 args.out_dir, name);
      return 2;
    }
  fs::create_directories(args.out_dir, ec);
  if (ec) {
    fmt::print(stderr, "error: cannot create the output directory {}: {}\n", args.out_dir,
               ec.message());
    return 2;
  }

  Progress progress(stdout, Progress::is_terminal(stdout), config.output.log_interval,
                    !args.quiet);
  try {
    const RunSummary summary = run_experiment(config, {args.out_dir, &progress});
    fmt::print("{}results: {}/results.h5, {}/summary.json\n", summary.to_text(), args.out_dir,
               args.out_dir);
    return 0;
  } catch (const BlowUp& e) {
    fmt::print(stderr, "\nerror: {}\n  the samples recorded so far are in {}/results.h5\n",
               e.what(), args.out_dir);
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "\nerror: {}\n", e.what());
    return 1;
  }
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run the three-phase experiment of a config");
  cmd->add_option("config", args->config, "TOML config file (e.g. configs/paper.toml)")
      ->required();
  cmd->add_option("--out", args->out_dir, "Output directory (created if missing)")
      ->capture_default_str();
  cmd->add_flag("--force", args->force, "Overwrite an earlier run's results in --out");
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--set", args->overrides,
                  "Override a config key, e.g. --set vibration.amplitude=1.47 (repeatable)");
  cmd->add_flag("--dry-run", args->dry_run,
                "Validate and print the resolved config with units; run nothing");
  cmd->add_flag("--quiet", args->quiet, "No progress output");
  return {cmd, [args] { return run(*args); }};
}

}  // namespace vt::cli
