#include "run/experiment.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "io/series_file.hpp"
#include "protocol/fork_points.hpp"
#include "protocol/protocol.hpp"
#include "run/detail/run_loop.hpp"
#include "setup/specimen.hpp"
#include "setup/specimen_checks.hpp"

namespace vt {

namespace fs = std::filesystem;

RunSummary run_experiment(const Config& config, const RunOptions& options) {
  Simulation sim = build_simulation(config);
  Protocol protocol(config, sim);
  return RunLoop(config, sim, protocol, RunRecord{}, RunOutputs::Start::Fresh, options).run();
}

RunSummary resume_experiment(Checkpoint checkpoint, const RunOptions& options) {
  // The series to continue must be this checkpoint's run, not another's.
  if (!options.out_dir.empty()) {
    std::string stored;
    try {
      stored = config_hash(parse_saved_config(stored_run_config(options.out_dir), options.out_dir));
    } catch (const std::exception& e) {
      throw CheckpointError(fmt::format("cannot continue {}: {}", options.out_dir, e.what()));
    }
    if (stored != config_hash(checkpoint.config))
      throw CheckpointError(fmt::format(
          "the checkpoint belongs to another run: its config (hash {}) differs from the one "
          "{} was written with (hash {}); to start a new run from it use "
          "`vibrotriax run --from-checkpoint FILE --out NEWDIR`",
          config_hash(checkpoint.config), options.out_dir, stored));
  }
  Protocol protocol(checkpoint.config, checkpoint.sim, checkpoint.protocol);
  return RunLoop(checkpoint.config, checkpoint.sim, protocol, checkpoint.record,
                 RunOutputs::Start::Continue, options)
      .run();
}

RunSummary fork_experiment(Checkpoint checkpoint, const Config& config,
                           const RunOptions& options) {
  check_fork_config(checkpoint.config, config, checkpoint.protocol);
  Protocol protocol(config, checkpoint.sim, checkpoint.protocol);
  return RunLoop(config, checkpoint.sim, protocol, checkpoint.record, RunOutputs::Start::Fresh,
                 options)
      .run();
}

}  // namespace vt
