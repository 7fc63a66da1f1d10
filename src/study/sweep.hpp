// What a sweep is: a base config, the keys that vary and their values, the
// seeds, and the cases they make (docs/model.md sections 6 and 7). Running them is
// sweep_run.hpp, their directory sweep_layout.hpp, their results
// sweep_collect.hpp.
//
// The sweep file (relative paths are relative to it):
//
//   [sweep]
//   base = "paper.toml"
//   set = ["vibration.duration = 0.4"]       # optional overrides of the base
//   grid = { "particles.friction" = [0.1, 0.3],        # every combination,
//            "compaction.pressure" = {from = 1e4, to = 1.6e5, count = 5, spacing = "log"} }
//   # zip = { ... }                          # or element by element (equal lengths)
//   # strain_amplitude = 1e-3                # vibration.amplitude = 2 pi f_v A_d
//   seeds = [1, 2, 3]                        # optional; default: the base's random.seed
//
// and the legacy form, which keeps its meaning and its numbers:
//
//   vary = "amplitude"                       # A_v at the fixed `frequency`
//   amplitudes = [0.061, 0.735]              # or amplitude_range = {from, to, count, spacing}
//   frequency = 125.0
//   # vary = "frequency": frequencies = [...] or frequency_range = {...},
//   # strain_amplitude = A_d (then A_v = 2 pi f_v A_d)
//
// Cases are numbered seed by seed: case k has seed seeds[k / n] and
// parameter point k % n of the n points (the grid's last key fastest).
#pragma once

#include <cstdint>
#include <optional>
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "config/config.hpp"
#include "protocol/fork_points.hpp"

namespace vt {

// How a sweep file gives its cases: every combination (`grid`), element by
// element (`zip`), or, in the legacy form, `vary = "amplitude"` or
// `vary = "frequency"` with a list of A_v or f_v.
enum class SweepForm { grid, zip, amplitude, frequency };
template <>
struct ChoiceNames<SweepForm> {
  static constexpr std::array<std::string_view, 4> names{"grid", "zip", "amplitude", "frequency"};
};
constexpr bool is_legacy(SweepForm form) {
  return form == SweepForm::amplitude || form == SweepForm::frequency;
}
// The key of the sweep file that lists the values: grid, zip, amplitudes or
// frequencies.
std::string_view values_key(SweepForm form);
// How sweep.h5 names the layout of the cases: "grid", or "zip" (which the
// legacy form's single list is too).
inline std::string layout_name(SweepForm form) {
  return form == SweepForm::grid ? "grid" : "zip";
}

// A varied key and its values, in TOML syntax (what --set takes).
struct SweepKey {
  std::string name;
  std::vector<std::string> values;
};

// A value as a table shows it: TOML's quotes taken off a string.
std::string value_text(const std::string& toml_value);

struct SweepCase {
  int index = 0;
  std::int64_t seed = 1;
  int point = 0;                    // which parameter point: the same for every seed
  std::vector<Setting> values;      // one per varied key (and A_v when it follows f_v)
  double amplitude = 0.0;           // A_v of the case's config, 1/s
  double frequency = 0.0;           // f_v, Hz

  double strain_amplitude() const;        // A_d = A_v / (2 pi f_v)
  double acceleration_amplitude() const;  // A_a = A_v 2 pi f_v, 1/s^2
  std::string name() const;  // "case 3 (seed 2, particles.friction = 0.3)"
};

struct Sweep {
  std::string path;                    // the sweep file
  std::string base_path;               // the base config, resolved
  std::vector<std::string> overrides;  // `set`, applied to the base
  SweepForm vary = SweepForm::grid;
  std::vector<SweepKey> keys;          // what varies, in the file's order
  // Settings of every case: the legacy form's fixed frequency.
  std::vector<Setting> fixed;
  std::optional<double> strain_amplitude;  // A_d: A_v follows f_v
  std::vector<std::int64_t> seeds;
  Config base;                         // the base config with `set` applied
  std::vector<SweepCase> cases;        // validated, numbered
  // The deepest state the cases of a seed share (shared_fork_point), and
  // a test program's stage past A whose end they share instead
  // (shared_fork_stage; -1: none).
  ProtocolPoint fork_point = ProtocolPoint::PointA;
  std::int64_t fork_stage = -1;

  std::vector<std::string> key_names() const;
  std::size_t points() const { return seeds.empty() ? 0 : cases.size() / seeds.size(); }
  // The seed's shared run: to point A and past it without vibration (the
  // reference curve), or to the end of compaction; a test program's runs
  // its stages to the fork and stops there.
  Config base_config(std::int64_t seed) const;
  // Whether a seed's base stops at the fork point (the end of compaction,
  // or a test program's point A) rather than running on past A.
  bool base_stops_at_fork() const;
  // Where the cases fork, for messages and sweep-cases.csv: "point A",
  // "the end of rest".
  std::string fork_text() const;
  // The base's checkpoint the cases fork from (without ".h5"), or "" when
  // they fork from nothing.
  std::string fork_checkpoint() const;
  Config case_config(const SweepCase& c) const;
  // Whether the cases fork from the end of compaction and some varied key
  // matters only from point A (vibration.*): then the cases with the same
  // values of the other keys share their shear to A.
  bool shares_point_a() const;
  // The case's config with only its keys that matter before A applied:
  // the shear its point A shares (vibration.enabled off, as a base's).
  Config shear_config(const SweepCase& c) const;
};

// Reads and validates a sweep file and its base config (every case config
// too). Throws ConfigError naming the file, the line and the key.
Sweep load_sweep(const std::string& path);

// The sweep as a file that load_sweep reads back to the same cases (the
// base path absolute): what a study writes into each sweep's directory.
std::string sweep_file_text(const Sweep& sweep);

}  // namespace vt
