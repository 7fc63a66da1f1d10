// What a sweep is: a base config, the values that vary, the seeds, and the
// cases they make (SPEC 6: delta_phi against A_v at fixed f_v, and against
// f_v at fixed A_d). Running them is sweep_run.hpp, their directory
// sweep_layout.hpp, their results sweep_collect.hpp.
//
// The sweep file:
//
//   [sweep]
//   base = "paper.toml"            # relative to the sweep file
//   set = ["vibration.duration=0.8"]   # optional overrides of the base
//   vary = "amplitude"             # A_v at the fixed `frequency`
//   amplitudes = [0.061, 0.735]    # 1/s, or amplitude_range = {from, to, count, spacing}
//   frequency = 125.0              # Hz
//   # vary = "frequency": frequencies = [...] or frequency_range = {...},
//   # strain_amplitude = A_d (then A_v = 2 pi f_v A_d)
//   seeds = [1, 2, 3]              # optional; default: the base's random.seed
//
// Cases are numbered seed by seed: case k has seed seeds[k / n] and value
// k % n of the n values.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrotriax/config.hpp"

namespace vt {

enum class SweepVariable { Amplitude, Frequency };

const char* sweep_variable_name(SweepVariable variable);  // "amplitude", "frequency"

struct SweepCase {
  int index = 0;
  std::int64_t seed = 1;
  int value_index = 0;       // which parameter value: the same for every seed
  double amplitude = 0.0;    // A_v, 1/s
  double frequency = 0.0;    // f_v, Hz

  double strain_amplitude() const;        // A_d = A_v / (2 pi f_v)
  double acceleration_amplitude() const;  // A_a = A_v 2 pi f_v, 1/s^2
  std::string name() const;  // "case 3 (seed 2, A_v = 0.5 1/s, f_v = 125 Hz)"
};

struct Sweep {
  std::string path;                    // the sweep file
  std::string base_path;               // the base config, resolved
  std::vector<std::string> overrides;  // `set`, applied to the base
  SweepVariable vary = SweepVariable::Amplitude;
  std::vector<double> values;          // A_v (1/s) or f_v (Hz)
  double frequency = 0.0;              // the fixed f_v when varying A_v
  double strain_amplitude = 0.0;       // the fixed A_d when varying f_v
  std::vector<std::int64_t> seeds;
  Config base;                         // the base config with `set` applied

  std::vector<SweepCase> cases() const;
  // Phases 1 and 2 of a seed, then the shear past A without vibration.
  Config base_config(std::int64_t seed) const;
  Config case_config(const SweepCase& c) const;
};

// Reads and validates a sweep file and its base config (every case config
// is validated too). Throws ConfigError naming the key.
Sweep load_sweep(const std::string& path);

}  // namespace vt
