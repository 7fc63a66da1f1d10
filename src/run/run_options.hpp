// How a run is asked to run (its directory, checkpoints, progress, where to
// stop), and how it stops when a signal asks it to.
#pragma once

#include <stdexcept>
#include <string>

#include "base/progress.hpp"
#include "checkpoint/checkpoint_schedule.hpp"
#include "protocol/fork_points.hpp"
#include "run/fault_injection.hpp"
#include "run/thread_tuner.hpp"

namespace vt {

struct RunOptions {
  std::string out_dir;          // empty: write no files (and no checkpoints)
  Progress* progress = nullptr; // optional
  CheckpointSchedule checkpoints;
  int keep_checkpoints = 3;
  FaultInjection fault;         // tests only
  // The threads of the run; the default (0 threads) leaves OpenMP's count
  // as it is and fixed.
  ThreadPlan threads{0, false, ""};
  // Where to stop before the protocol's end (a sweep's shared compaction):
  // EndOfCompaction or PointA, after that state's checkpoint; Never: at the end.
  ProtocolPoint stop_at = ProtocolPoint::Never;
  // Or, in a test program, once the stage of this index has ended (a sweep
  // that forks past point A); -1: not.
  std::int64_t stop_after_stage = -1;
};

// Stopped by SIGINT or SIGTERM after writing a checkpoint.
struct Interrupted : std::runtime_error {
  Interrupted(int sig, const std::string& path);
  int signal;
  std::string checkpoint;
};

}  // namespace vt
