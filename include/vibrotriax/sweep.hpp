// Parameter sweeps of the vibration (SPEC 6: delta_phi against A_v at fixed
// f_v, and against f_v at fixed A_d). Phases 1 and 2 do not depend on
// vibration.*, so they run once per seed (DIR/seed-<s>/base, which continues
// the shear past A without vibration: the reference curve), and every case
// forks from that seed's point-A checkpoint into DIR/case-<k>. A case gives
// bitwise the summary of a standalone run of its config.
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
#include <cstdio>
#include <string>
#include <vector>

#include "vibrotriax/config.hpp"
#include "vibrotriax/experiment.hpp"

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

// The layout of a sweep directory.
std::string sweep_base_dir(const std::string& out, std::int64_t seed);   // DIR/seed-<s>/base
std::string sweep_point_a(const std::string& out, std::int64_t seed);    // .../checkpoints/point-A.h5
std::string sweep_case_dir(const std::string& out, int index);           // DIR/case-<k>

// DIR/sweep-cases.csv: the case list, so that sweep-collect needs only DIR.
void write_case_list(const Sweep& sweep, const std::string& out);

// Whether DIR/case-<k>/summary.json says completed. Throws ConfigError when
// the directory holds a run of another config (a changed sweep file).
bool case_completed(const Sweep& sweep, const std::string& out, const SweepCase& c);

// Runs one case: makes or waits for its seed's point-A checkpoint (see
// ensure_point_a), then forks from it (or, after a SIGINT/SIGTERM, resumes
// the case from its own newest checkpoint). `log` gets a line when the case
// has to wait or make the base (nullptr: silent).
RunSummary run_case(const Sweep& sweep, const std::string& out, const SweepCase& c,
                    const RunOptions& options, double base_timeout, std::FILE* log);

// The point-A checkpoint of `seed`, made if needed. Concurrent tasks (a job
// array, --jobs) agree through DIR/seed-<s>/base.lock (flock, released when
// its holder dies): whoever holds it makes, resumes or finishes the base;
// the others poll until point-A.h5 exists, at most `timeout` seconds.
std::string ensure_point_a(const Sweep& sweep, const std::string& out, std::int64_t seed,
                           const RunOptions& options, double timeout, std::FILE* log);

struct SweepRow {
  SweepCase c;
  double phi_a_deg = 0, phi_b_deg = 0, delta_phi_deg = 0;
  double eps_v_a = 0, eps_v_b = 0, delta_eps_v = 0;
  double wall_seconds = 0;  // the case's own (vibration stage) wall time
};

struct SweepCollection {
  std::vector<SweepRow> rows;        // the finished cases
  std::vector<std::string> missing;  // "case 3 (seed 2, A_v = 0.5 1/s, f_v = 125 Hz): why"
  int cases = 0;
};

// Reads the case list and every finished case's summary.json, writes
// DIR/sweep.csv and DIR/sweep.h5 (group `cases`; with several seeds also
// DIR/sweep_stats.csv and group `stats`: mean and standard deviation per
// parameter value). Throws std::runtime_error when DIR is not a sweep.
SweepCollection collect_sweep(const std::string& out);

}  // namespace vt
