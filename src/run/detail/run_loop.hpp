// The loop of a run: steps the protocol to its end and does, at each step,
// what the run owes its outputs: samples, snapshots, stage records and
// stage-end checkpoints, periodic checkpoints, progress, a clean stop on a
// signal; and at the end the summary, or on a failure a summary that says
// so. Shared by fresh, resumed and forked runs (experiment.hpp).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "base/progress.hpp"
#include "config/config.hpp"
#include "engine/simulation.hpp"
#include "protocol/fork_points.hpp"
#include "protocol/protocol.hpp"
#include "protocol/run_record.hpp"
#include "run/detail/run_outputs.hpp"
#include "run/run_options.hpp"
#include "run/run_summary.hpp"
#include "run/thread_tuner.hpp"

namespace vt {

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
  void record_stage_points(StageRecord& stage) const;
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
  ThreadTuner tuner_;
  void describe_host(RunSummary& summary) const;
};

}  // namespace vt
