// vibrotriax command line: `run` the experiment, `info` about the build.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include "cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"vibrotriax: DEM triaxial test of a granular sample, sheared then vibrated"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(VIBROTRIAX_VERSION));

  vt::cli::RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "Run the three-phase experiment of a config");
  run_cmd->add_option("config", run.config, "TOML config file (e.g. configs/paper.toml)")
      ->required();
  run_cmd->add_option("--out", run.out_dir, "Output directory (created if missing)")
      ->capture_default_str();
  run_cmd->add_flag("--force", run.force, "Overwrite an earlier run's results in --out");
  run_cmd->add_option("--threads", run.threads, "OpenMP threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  run_cmd->add_option("--set", run.overrides,
                      "Override a config key, e.g. --set vibration.amplitude=1.47 (repeatable)");
  run_cmd->add_flag("--dry-run", run.dry_run,
                    "Validate and print the resolved config with units; run nothing");
  run_cmd->add_flag("--quiet", run.quiet, "No progress output");

  CLI::App* info_cmd = app.add_subcommand("info", "Print version, build and dependency information");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (*run_cmd) return vt::cli::run_command(run);
  if (*info_cmd) return vt::cli::info_command();
  return 2;
}
