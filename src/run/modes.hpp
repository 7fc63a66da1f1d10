// The packing's first axial mode, measured: from a saved state (the end of
// compaction, or point A) the vibrated wall pair gives one short pulse of
// the strain-rate law (vibration.mode = "pulse") and is then held, and the
// axial stress rings down. Its dominant frequency is f_1, the first mode
// the vibration can drive, and the envelope's decay its damping ratio
// (docs/studies.md, "What controls the weakening").
#pragma once

#include <string>

#include "checkpoint/checkpoint.hpp"
#include "observe/ring_down.hpp"
#include "run/run_options.hpp"

namespace vt {

struct ModesRequest {
  double strain = 1e-5;            // the pulse's strain amplitude A_v / omega_p
  double pulse_frequency = 0.0;    // Hz; 0: twice the mode's, found by a first pulse
  double duration = 0.05;          // s of record after the state
};

struct ModesResult {
  RingDown mode;                   // f_1 and its damping ratio
  std::string state;               // "end-compaction" or "point-A"
  std::string axis;                // the vibrated pair's axis
  double time = 0.0;               // s, the state's run time
  double pulse_frequency = 0.0;    // Hz, the pulse measured with
};

// Runs the pulse from `checkpoint` into options.out_dir (a run directory of
// its own, with its unpulsed twin in DIR/at-rest) and writes DIR/modes.json. A state at the end of compaction is
// sheared by a negligible strain first, so that it vibrates with the
// friction it is sheared and vibrated with. Throws ConfigError when the
// checkpoint is at neither state, or of a periodic cell (which has no wave
// between walls).
ModesResult measure_modes(const Checkpoint& checkpoint, const ModesRequest& request,
                          const RunOptions& options);

// The modes.json a measurement wrote in `dir`: f_1 in Hz, or NaN without one.
double measured_first_mode(const std::string& dir);

}  // namespace vt
