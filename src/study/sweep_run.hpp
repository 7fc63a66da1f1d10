// Running the cases of a sweep. The cases of a seed share every stage
// before the first their varied keys touch (Sweep::fork_point): a base run
// per seed (DIR/seed-<s>/base) makes that state once, to point A (and
// then continues the shear past A without vibration: the reference
// curve) or to the end of compaction, and every case forks from it into
// DIR/case-<k>; cases that share nothing run whole. Cases forked from the
// end of compaction that also vary the vibration share one shear per value
// of their shear keys. A case gives bitwise the summary of a standalone
// run of its config.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "run/experiment.hpp"
#include "study/sweep.hpp"

namespace vt {

// Whether DIR/case-<k>/summary.json says completed. Throws ConfigError when
// the directory holds a run of another config (a changed sweep file).
bool case_completed(const Sweep& sweep, const std::string& out, const SweepCase& c);

// Runs one case: makes or waits for its seed's shared state (see
// ensure_fork_state), then forks from it (or, after a SIGINT/SIGTERM,
// resumes the case from its own newest checkpoint). `log` gets a line when
// the case has to wait or make the base (nullptr: silent).
RunSummary run_case(const Sweep& sweep, const std::string& out, const SweepCase& c,
                    const RunOptions& options, double base_timeout, std::FILE* log);

// The state the cases of `seed` fork from, made if needed. Concurrent tasks
// (a job array, --jobs) agree through DIR/seed-<s>/base.lock (flock,
// released when its holder dies): whoever holds it makes, resumes or
// finishes the base; the others poll until the state exists, at most
// `timeout` seconds.
std::string ensure_fork_state(const Sweep& sweep, const std::string& out, std::int64_t seed,
                              const RunOptions& options, double timeout, std::FILE* log);

// For a sweep whose cases fork from the end of compaction but also vary
// the vibration (Sweep::shares_point_a): the point A of the case's shear
// keys' values, made once from the seed's compacted state into
// DIR/seed-<s>/point-A-<hash> (its lock beside it), which every case with
// those values forks from.
std::string ensure_point_a(const Sweep& sweep, const std::string& out, const SweepCase& c,
                           const RunOptions& options, double timeout, std::FILE* log);

}  // namespace vt
