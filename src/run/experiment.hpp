// The experiment of a config, run from a fresh specimen, continued from one of
// its own checkpoints, or started anew from a saved state (run_loop.hpp does
// the stepping and the outputs).
#pragma once

#include "checkpoint/checkpoint.hpp"
#include "config/config.hpp"
#include "run/run_options.hpp"
#include "run/run_summary.hpp"

namespace vt {

// Runs all stages from a fresh specimen into options.out_dir: results.h5 as it
// goes, checkpoints, and summary.json at the end.
RunSummary run_experiment(const Config& config, const RunOptions& options);

// Continues the run in options.out_dir from one of its checkpoints: the
// series is cut back to the checkpoint's samples and continued, so the
// outputs equal those of an uninterrupted run.
RunSummary resume_experiment(Checkpoint checkpoint, const RunOptions& options);

// Starts a new run in options.out_dir from a saved state with a (possibly
// changed) config; see check_fork_config (protocol/fork_points.hpp) for what may change.
RunSummary fork_experiment(Checkpoint checkpoint, const Config& config,
                           const RunOptions& options);

}  // namespace vt
