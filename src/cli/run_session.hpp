// What `run` and `resume` share: the checkpoint options, threads, and how a
// run's outcome becomes a message and an exit code.
#pragma once

#include <functional>
#include <string>

#include "run/experiment.hpp"
#include "run/thread_tuner.hpp"

namespace CLI {
class App;
}

namespace vt::cli {

struct SessionArgs {
  int threads = 0;
  std::string checkpoint_every = "600";
  int keep = 3;
  bool quiet = false;
  bool profile = false;
  std::string inject_nan;   // "STEP:ID", fault injection for tests (hidden)
};

// The threads of a run: `requested` (--threads) fixed, or the budget of the
// process (base/thread_budget.hpp), which the run may lower while fewer
// threads run faster.
ThreadPlan thread_plan(int requested);

// Adds --threads, --checkpoint-every, --keep and --quiet to a subcommand.
void add_session_options(CLI::App& cmd, SessionArgs& args);

// Sets threads and signal handlers, fills RunOptions (with progress), calls
// `run`, prints the summary or the error. Exit codes: 0 done, 1 failed run,
// 2 bad input, 128 + signal when stopped by SIGINT/SIGTERM.
// `report`, when given, is printed in place of the run's summary (a
// measurement built on a run says its own result).
int run_session(const SessionArgs& args, const std::string& out_dir, double log_interval,
                const std::function<RunSummary(const RunOptions&)>& run,
                const std::function<std::string()>& report = {});

}  // namespace vt::cli
