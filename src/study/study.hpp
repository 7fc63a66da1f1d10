// A study: several sweeps run as one (docs/model.md section 7), their seeds and overrides in
// common, with the reference pair (the base config with and without
// vibration) among their runs. `vibrotriax study` runs it; each sweep's
// directory is a normal sweep directory with its resolved sweep file.
//
// The study file:
//
//   [study]
//   title = "Vibration-induced weakening"
//   seeds = [1, 2, 3]                # optional: every sweep's seeds
//   set = ["vibration.duration=0.4"] # optional: added to every sweep's `set`
//   reference = "amplitude"          # the sweep that holds the reference pair
//   sweeps = [ { name = "amplitude", file = "sweep-amplitude.toml", title = "..." }, ... ]
//
// DIR/<name>/sweep.toml is each sweep as the study runs it (load_sweep
// reads it); DIR/<name>/seed-<s> is shared, as a link to the first sweep's,
// when the two make the same base run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "study/sweep.hpp"

namespace vt {

struct StudySweep {
  std::string name, title;
  std::string source;   // the sweep file named by the study
  Sweep sweep;          // as the study runs it: DIR/<name>/sweep.toml
};

struct Study {
  std::string path, title;
  std::vector<std::int64_t> seeds;
  std::vector<std::string> overrides;
  std::string reference;               // the name of the sweep with the reference pair
  std::vector<StudySweep> sweeps;
};

// Reads the study file and every sweep it names, validated with the
// study's seeds and overrides. Throws ConfigError naming file, line, key.
Study load_study(const std::string& path);

// Writes DIR/<name>/sweep.toml for every sweep and reloads it from there
// (so that each case runs from a file in its directory), and links the
// bases that two sweeps share. Throws ConfigError as load_sweep.
void prepare_study(Study& study, const std::string& out);

// The reference pair, as paths relative to DIR: the case of the reference
// sweep at the base config's vibration (the first seed), and that seed's
// base run without vibration. Empty when the sweep has none.
struct ReferencePair {
  std::string vibrated, novib;
};
ReferencePair reference_pair(const Study& study);

}  // namespace vt
