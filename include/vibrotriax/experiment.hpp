// The reference experiment from a config: build the sample, run the protocol,
// record the time series, and summarise points A and B.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vibrotriax/checkpoint.hpp"
#include "vibrotriax/checkpoint_schedule.hpp"
#include "vibrotriax/config.hpp"
#include "vibrotriax/json_writer.hpp"
#include "vibrotriax/progress.hpp"
#include "vibrotriax/run_record.hpp"
#include "vibrotriax/sample.hpp"
#include "vibrotriax/simulation.hpp"

namespace vt {

// Steps between samples: output.sample_every, or about 20 per vibration period.
std::int64_t sample_interval(const Config& config, double dt);

struct RunSummary {
  std::string status = "completed";     // or "failed"
  std::string error;
  std::int64_t particles = 0;
  double dt = 0.0;
  int threads = 1;
  bool vibration = true;
  double phi_a_deg = 0, phi_b_deg = 0, delta_phi_deg = 0;
  double sigma_z_a = 0, sigma_z_b = 0;
  double eps_z_a = 0, eps_v_a = 0, eps_v_b = 0;
  double compaction_stress_error = 0, compaction_unbalanced = 0;
  double lateral_stress_shear = 0, lateral_stress_final = 0;  // time averages, Pa
  std::vector<StageRecord> stages;
  std::int64_t total_steps = 0;
  double wall_seconds = 0.0;
  std::int64_t neighbor_builds = 0;
  StageTimes times;                     // this session's step breakdown
  std::int64_t session_steps = 0;       // steps run in this session

  double particle_steps_per_second() const;
  JsonObject to_json() const;
  std::string to_text() const;
  std::string profile_text() const;     // the step breakdown, for --profile
};

struct RunOptions {
  std::string out_dir;          // empty: write no files (and no checkpoints)
  Progress* progress = nullptr; // optional
  CheckpointSchedule checkpoints;
  int keep_checkpoints = 3;
  // Fault injection for tests: after this step, particle (id) gets a NaN
  // position and velocity; the next step must detect and report it. -1: off.
  std::int64_t inject_nan_step = -1;
  std::int64_t inject_nan_particle = 0;
};

// Stopped by SIGINT or SIGTERM after writing a checkpoint.
struct Interrupted : std::runtime_error {
  Interrupted(int sig, const std::string& path);
  int signal;
  std::string checkpoint;
};

// Runs all stages from a fresh sample. Writes DIR/results.h5 as it goes,
// checkpoints into DIR/checkpoints, and DIR/summary.json at the end; on a
// failure (blow-up, no convergence) flushes what was recorded, writes
// summary.json with status "failed", and rethrows.
RunSummary run_experiment(const Config& config, const RunOptions& options);

// Continues the run in options.out_dir from one of its checkpoints: the
// series is cut back to the checkpoint's samples and continued, so the
// outputs equal those of an uninterrupted run.
RunSummary resume_experiment(Checkpoint checkpoint, const RunOptions& options);

// Starts a new run in options.out_dir from a saved state with a (possibly
// changed) config; see check_fork_config for what may change.
RunSummary fork_experiment(Checkpoint checkpoint, const Config& config,
                           const RunOptions& options);

// Throws ConfigError naming the first key that differs between the saved
// and the new config but may not change any more at the saved state: the
// sample, material and integrator never; shear.* and particles.friction only
// during compaction; vibration.* until the vibration (or the shear past A)
// has begun; output.* always.
void check_fork_config(const Config& saved, const Config& wanted, const ProtocolState& state);

}  // namespace vt
