// The results of a sweep: every finished case's numbers from its
// summary.json, and the statistics over the seeds per parameter value, as
// CSV tables and as an HDF5 file.
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "study/sweep.hpp"

namespace vt {

struct SweepRow {
  SweepCase c;
  double phi_a_deg = 0, phi_b_deg = 0, delta_phi_deg = 0;
  double eps_v_a = 0, eps_v_b = 0, delta_eps_v = 0;
  double permanent_axial_strain = 0, permanent_volumetric_strain = 0;
  // The field's variables at A and B, and the vibration in dimensionless
  // form (summary.json's vibration_variables); NaN from an older version.
  double granular_temperature_a = NAN, granular_temperature_b = NAN, contact_strain_a = NAN;
  double strain_amplitude = NAN, velocity_scaled = NAN, acceleration_scaled = NAN;
  double displacement_scaled = NAN, strain_over_contact_strain = NAN;
  double first_mode = NAN;  // Hz, f_1 of the state the case vibrates from, if measured
  double frequency_over_f1 = NAN, cycles = NAN;
  double dynamic_modulus = NAN, loss_factor = NAN;   // the settled periods' means
  double coordination_b = NAN, sliding_fraction_b = NAN;  // window means at B
  double wall_seconds = 0;  // the case's own stage's wall time: the vibration, or a program's last
  // A test program's results by stage: "<stage>_phi_B_deg" of each
  // vibration, "<stage>_recovery_strain" of each shear after one.
  std::vector<std::pair<std::string, double>> stage_results;
};

struct SweepCollection {
  std::vector<SweepRow> rows;        // the finished cases
  std::vector<std::string> missing;  // "case 3 (seed 2, vibration.amplitude = 0.5): why"
  int cases = 0;
};

// Reads the case list and every finished case's summary.json (and the
// first axial mode measured at its point A: CASE/modes-point-A, or its
// base's when it forks from point A), writes
// DIR/sweep.csv and DIR/sweep.h5 (group `cases`; with several seeds also
// DIR/sweep_stats.csv and group `stats`: mean and standard deviation per
// parameter point). Throws std::runtime_error when DIR is not a sweep.
SweepCollection collect_sweep(const std::string& out);

}  // namespace vt
