// The cases of one or more sweeps on this machine, `jobs` child processes
// at a time (this binary, `sweep FILE --out DIR --case K`): what `sweep`
// runs, and `study` for all its sweeps at once, so that the bases of every
// seed run side by side and the cores stay busy to the end. A line with the
// case's outcome and the ETA of the whole as each case ends; SIGINT and
// SIGTERM are passed on (each case checkpoints and stops).
#pragma once

#include <string>
#include <vector>

#include "cli/run_session.hpp"
#include "study/sweep.hpp"

namespace vt::cli {

struct SweepTask {
  const Sweep* sweep;
  std::string file;  // the sweep file the children read
  std::string out;   // its directory
};

struct CaseSchedule {
  int jobs = 1, threads = 1;
  std::string checkpoint_every;
  int keep = 3;
  double base_timeout = 86400.0;
};

struct ScheduleOutcome {
  int to_run = 0, done_before = 0, failed = 0;
  int stopped_by = 0;   // the signal that stopped the schedule, or 0
  double seconds = 0.0;
};

// Cases at once by default: the cores over the threads of each.
int default_jobs(int threads);

// Writes each sweep's case list, runs the cases not yet completed, returns
// how it went. Throws ConfigError when a directory holds another sweep.
ScheduleOutcome run_cases(const std::vector<SweepTask>& tasks, const CaseSchedule& schedule);

}  // namespace vt::cli
