// What a run records about itself besides the physical state. It is saved in
// checkpoints, so that a resumed run reports as one uninterrupted run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vt {

struct StageRecord {
  std::string name;
  std::int64_t steps = 0;
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
};

struct RunRecord {
  std::vector<StageRecord> stages;       // finished stages
  std::int64_t stage_first_step = 0;     // step at which the current stage began
  double stage_wall_seconds = 0.0;       // wall time of the current stage in earlier sessions
  double wall_seconds = 0.0;             // wall time of earlier sessions
  std::int64_t series_rows = 0;          // samples in results.h5 up to this state
};

}  // namespace vt
