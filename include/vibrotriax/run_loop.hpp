// The loop of a run: steps the protocol to its end and does, at each step,
// what the run owes its outputs: samples, snapshots, stage records and
// stage-end checkpoints, periodic checkpoints, progress, a clean stop on a
// signal; and at the end the summary, or on a failure a summary that says
// so. Shared by fresh, resumed and forked runs (experiment.hpp).
#pragma once

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "vibrotriax/checkpoint_schedule.hpp"
#include "vibrotriax/config.hpp"
#include "vibrotriax/fault_injection.hpp"
#include "vibrotriax/fork_stage.hpp"
#include "vibrotriax/progress.hpp"
#include "vibrotriax/protocol.hpp"
#include "vibrotriax/run_outputs.hpp"
#include "vibrotriax/run_record.hpp"
#include "vibrotriax/run_summary.hpp"
#include "vibrotriax/simulation.hpp"

namespace vt {

struct RunOptions {
  std::string out_dir;          // empty: write no files (and no checkpoints)
  Progress* progress = nullptr; // optional
  CheckpointSchedule checkpoints;
  int keep_checkpoints = 3;
  FaultInjection fault;         // tests only
  // Where to stop before the protocol's end (a sweep's shared compaction):
  // EndOfCompaction or PointA, after that state's checkpoint; Never: at the end.
  ProtocolPoint stop_at = ProtocolPoint::Never;
};

// Stopped by SIGINT or SIGTERM after writing a checkpoint.
struct Interrupted : std::runtime_error {
  Interrupted(int sig, const std::string& path);
  int signal;
  std::string checkpoint;
};

class RunLoop {
 public:
  // `record` is the run's record up to the state in `sim` and `protocol`;
  // a continued run's outputs are cut back to that state.
  RunLoop(const Config& config, Simulation& sim, Protocol& protocol, RunRecord record,
          RunOutputs::Start start, const RunOptions& options);

  // Runs to the protocol's end (or options.stop_at) and returns the summary
  // (also in summary.json). A failure (blow-up, no convergence, I/O) flushes what was
  // recorded, writes summary.json with status "failed" and is rethrown;
  // a stop signal ends with a checkpoint and Interrupted.
  RunSummary run();

 private:
  using Clock = std::chrono::steady_clock;
  void start();
  void step();
  Observation sample();
  void end_stage(const std::string& label);
  void report_progress();
  std::string checkpoint(const std::string& name);
  void record_failure(const std::exception& error);
  RunSummary finish();
  RunSummary stop_early();
  RunRecord record_now() const;
  double session_seconds() const;
  std::string stage_label() const;

  const Config& config_;
  Simulation& sim_;
  Protocol& protocol_;
  RunRecord record_;
  RunOutputs::Start start_;
  const RunOptions& options_;
  Clock::time_point session_start_ = Clock::now(), stage_start_ = session_start_;
  std::int64_t first_step_;
  RunOutputs outputs_;
  CheckpointClock checkpoint_clock_;
  Observation last_;  // the latest sample
};

}  // namespace vt
