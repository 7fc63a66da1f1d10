// What a run records about itself besides the physical state. It is saved in
// checkpoints, so that a resumed run reports as one uninterrupted run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "observe/dynamic_response.hpp"
#include "observe/energy_balance.hpp"

namespace vt {

struct StageRecord {
  std::string name;
  std::int64_t steps = 0;
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
  EnergyBalance energy;                  // the ledger at the stage's end
};

struct RunRecord {
  std::vector<StageRecord> stages;       // finished stages
  std::int64_t stage_first_step = 0;     // step at which the current stage began
  double stage_wall_seconds = 0.0;       // wall time of the current stage in earlier sessions
  double wall_seconds = 0.0;             // wall time of earlier sessions
  std::int64_t series_rows = 0;          // samples in results.h5 up to this state
  std::int64_t period_rows = 0;          // vibration periods in results.h5 up to this state
  double initial_energy = 0.0;           // J, E_0: kinetic + elastic at the start
  // The contact network (network_values) at point A, and summed over the
  // samples in point B's window.
  std::vector<double> network_at_a, network_window_sum;
  std::int64_t network_window_samples = 0;
  // The same for the field's variables (field_values), over the same
  // samples; empty in a checkpoint of a version before them.
  std::vector<double> field_at_a, field_window_sum;
  // The vibrated axis's strain amplitude (the periods' first harmonic)
  // summed over the whole periods from the third on, once the servo has
  // settled: what an axial_stress vibration delivers.
  double strain_amplitude_sum = 0.0;
  std::int64_t strain_amplitude_periods = 0;
  PeriodSamples period;                  // the vibration period in progress
};

}  // namespace vt
