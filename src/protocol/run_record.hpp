// What a run records about itself besides the physical state. It is saved in
// checkpoints, so that a resumed run reports as one uninterrupted run.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "observe/dynamic_response.hpp"
#include "observe/energy_balance.hpp"

namespace vt {

// The axial stress and the strains at a point of a stage: Pa, ln(l / L).
struct StagePoint {
  double sigma_z = NAN, eps_z = NAN, eps_v = NAN;
};

struct StageRecord {
  std::string name;
  std::int64_t steps = 0;
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
  EnergyBalance energy;                  // the ledger at the stage's end
  // A [[stage]] list's stage (NaN in the reference's, whose summary has A
  // and B): its end, a windowed stage's window means (its point B), and a
  // shear after a vibration's strain to bring sigma_z back to A's.
  StagePoint end{}, window{};
  double recovery_strain = NAN;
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
  // The dynamic response summed over the whole periods from the third on,
  // once the first period's yielding and the servo have settled: the
  // strain amplitude an axial_stress vibration delivers, and the secant
  // modulus and loss factor of a strain-controlled cycle.
  struct SettledPeriods {
    std::int64_t count = 0;
    double strain_amplitude = 0.0, dynamic_modulus = 0.0, loss_factor = 0.0;  // sums
    void add(const PeriodResponse& r) {
      ++count;
      strain_amplitude += r.eps_z_amplitude;
      dynamic_modulus += r.dynamic_modulus;
      loss_factor += r.loss_factor;
    }
    double mean(double sum) const { return count > 0 ? sum / static_cast<double>(count) : NAN; }
  };
  SettledPeriods settled;
  PeriodSamples period;                  // the vibration period in progress
};

}  // namespace vt
