// The checkpoints of a run directory: DIR/checkpoints/step-<step>.h5 written
// periodically (the last `keep` are kept), and named ones at stage ends
// (end-compaction.h5, point-A.h5, final.h5) that are never deleted.
#pragma once

#include <string>
#include <vector>

#include "checkpoint/checkpoint.hpp"

namespace vt {

class CheckpointStore {
 public:
  CheckpointStore(const std::string& run_dir, int keep);

  // Write and return the path.
  std::string save_periodic(const Config& config, const Simulation& sim,
                            const ProtocolState& protocol, const RunRecord& record);
  std::string save_named(const std::string& name, const Config& config, const Simulation& sim,
                         const ProtocolState& protocol, const RunRecord& record);

  // The valid checkpoint with the highest step in DIR/checkpoints; files that
  // fail to load are listed in `skipped` with the reason. Throws
  // CheckpointError if there is none.
  static std::string newest_valid(const std::string& run_dir, std::vector<std::string>& skipped);

 private:
  std::string dir_;
  int keep_;
};

}  // namespace vt
