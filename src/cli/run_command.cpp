#include <cstdio>
#include <filesystem>

#include <fmt/format.h>
#include <omp.h>

#include "cli/commands.hpp"
#include "vibrotriax/config.hpp"
#include "vibrotriax/experiment.hpp"
#include "vibrotriax/simulation.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

int run_command(const RunArgs& args) {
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

}  // namespace vt::cli
