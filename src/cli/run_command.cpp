#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "checkpoint/checkpoint.hpp"
#include "cli/commands.hpp"
#include "cli/run_session.hpp"
#include "config/config.hpp"
#include "protocol/fork_points.hpp"
#include "run/experiment.hpp"
#include "setup/specimen_checks.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

namespace {

struct RunArgs {
  std::string config;
  std::string out_dir = "out";
  bool force = false;
  std::vector<std::string> overrides;
  bool dry_run = false;
  std::string from_checkpoint;
  SessionArgs session;
};

// Never overwrite an earlier run's results by accident.
bool prepare_output_dir(const std::string& dir, bool force) {
  for (const char* name : {"results.h5", "summary.json"})
    if (fs::exists(fs::path(dir) / name) && !force) {
      fmt::print(stderr,
                 "error: {} already holds a run's results ({}); use --force to overwrite, or "
                 "another --out\n",
                 dir, name);
      return false;
    }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    fmt::print(stderr, "error: cannot create the output directory {}: {}\n", dir, ec.message());
    return false;
  }
  if (force) fs::remove_all(fs::path(dir) / "checkpoints", ec);
  return true;
}

int run(const RunArgs& args) {
  // From a checkpoint the config is the saved one, unless a file is given;
  // --set applies on top of either.
  Checkpoint checkpoint;
  Config config;
  try {
    if (!args.from_checkpoint.empty()) {
      checkpoint = read_checkpoint(args.from_checkpoint);
      config = args.config.empty()
                   ? parse_saved_config(to_toml(checkpoint.config), args.from_checkpoint,
                                        args.overrides)
                   : load_run_config(args.config, args.overrides);
      check_fork_config(checkpoint.config, config, checkpoint.protocol);
    } else if (args.config.empty()) {
      fmt::print(stderr, "error: run needs a config file, or --from-checkpoint FILE\n");
      return 2;
    } else {
      config = load_run_config(args.config, args.overrides);
    }
  } catch (const std::exception& e) {  // ConfigError, CheckpointError
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  if (args.dry_run) {
    fmt::print("# resolved config of {}\n{}",
               args.config.empty() ? args.from_checkpoint : args.config, describe(config));
    return 0;
  }
  if (!prepare_output_dir(args.out_dir, args.force)) return 2;
  return run_session(args.session, args.out_dir, config.output.log_interval,
                     [&](const RunOptions& options) {
                       return args.from_checkpoint.empty()
                                  ? run_experiment(config, options)
                                  : fork_experiment(std::move(checkpoint), config, options);
                     });
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run the experiment of a config: compaction, shear, vibration");
  cmd->add_option("config", args->config, "TOML config file (e.g. configs/paper.toml)");
  cmd->add_option("--out", args->out_dir, "Output directory (created if missing)")
      ->capture_default_str();
  cmd->add_flag("--force", args->force, "Overwrite an earlier run's results in --out");
  cmd->add_option("--set", args->overrides,
                  "Override a config key, e.g. --set vibration.amplitude=1.47 (repeatable)");
  cmd->add_flag("--dry-run", args->dry_run,
                "Validate and print the resolved config with units; run nothing");
  cmd->add_option("--from-checkpoint", args->from_checkpoint,
                  "Start from a saved state (e.g. DIR/checkpoints/point-A.h5); only keys that "
                  "may still change there can differ (vibration.* at point A)");
  add_session_options(*cmd, args->session);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace vt::cli
