// `vibrotriax sweep SWEEP.toml`: list the cases, run one (a job-array task),
// or run them all on this machine, --jobs at a time. Each case runs in a
// child process (this binary, `sweep --case K`), so a crash or a blow-up
// stays in its case, and the parent only schedules and reports.
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "base/progress.hpp"
#include "cli/commands.hpp"
#include "cli/run_session.hpp"
#include "cli/sweep_scheduler.hpp"
#include "study/sweep.hpp"
#include "study/sweep_collect.hpp"
#include "study/sweep_layout.hpp"
#include "study/sweep_run.hpp"

namespace vt::cli {

namespace {

struct SweepArgs {
  std::string file;
  std::string out;
  bool list = false;
  int case_index = -1;
  int jobs = 0;
  double base_timeout = 86400.0;
  SessionArgs session;
};

int list_cases(const Sweep& sweep) {
  fmt::print("# {}: {} {} point{} x {} seed{} = {} cases, forked from {}\n", sweep.path,
             name_of(sweep.vary),
             sweep.points(), sweep.points() == 1 ? "" : "s", sweep.seeds.size(),
             sweep.seeds.size() == 1 ? "" : "s", sweep.cases.size(), sweep.fork_text());
  fmt::print("# A_v [1/s], f_v [Hz], A_d = A_v / (2 pi f_v) [1], A_a = A_v 2 pi f_v [1/s^2]\n");
  // The varied keys, but A_v and f_v once, in their own columns.
  std::vector<std::size_t> shown;
  for (std::size_t k = 0; k < sweep.keys.size(); ++k)
    if (sweep.keys[k].name != "vibration.amplitude" && sweep.keys[k].name != "vibration.frequency")
      shown.push_back(k);
  std::string header = fmt::format("{:<5} {:<6}", "case", "seed");
  for (const std::size_t k : shown) header += fmt::format(" {:<22}", sweep.keys[k].name);
  fmt::print("{} {:<22} {:<22} {:<22} {}\n", header, "A_v", "f_v", "A_d", "A_a");
  for (const SweepCase& c : sweep.cases) {
    std::string row = fmt::format("{:<5} {:<6}", c.index, c.seed);
    for (const std::size_t k : shown) row += fmt::format(" {:<22}", value_text(c.values[k].value));
    fmt::print("{} {:<22} {:<22} {:<22} {}\n", row, c.amplitude, c.frequency, c.strain_amplitude(),
               c.acceleration_amplitude());
  }
  return 0;
}

// One case in this process: what a job-array task runs.
int run_one(const SweepArgs& args, const Sweep& sweep) {
  if (args.case_index >= static_cast<int>(sweep.cases.size())) {
    fmt::print(stderr, "error: --case {} is out of range: {} has cases 0 to {}\n", args.case_index,
               args.file, sweep.cases.size() - 1);
    return 2;
  }
  const SweepCase& c = sweep.cases[static_cast<std::size_t>(args.case_index)];
  // Line by line: stdout and stderr may share one log file (--jobs).
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  try {
    write_case_list(sweep, args.out);
    if (case_completed(sweep, args.out, c)) {
      fmt::print("{} is already completed ({}/summary.json): skipped\n", c.name(),
                 sweep_case_dir(args.out, c.index));
      return 0;
    }
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  fmt::print("{}\n", c.name());
  std::fflush(stdout);
  return run_session(args.session, sweep_case_dir(args.out, c.index),
                     sweep.base.output.log_interval, [&](const RunOptions& options) {
                       return run_case(sweep, args.out, c, options, args.base_timeout, stdout);
                     });
}

// The final report; the exit code of the sweep.
int report(const SweepArgs& args, const Sweep& sweep, const ScheduleOutcome& outcome) {
  const SweepCollection collection = collect_sweep(args.out);
  if (outcome.stopped_by != 0) {
    fmt::print(stderr,
               "stopped by {} with {} of {} cases done: run the same command again to continue "
               "(finished cases are kept, stopped ones resume from their checkpoints)\n",
               outcome.stopped_by == SIGINT ? "SIGINT" : "SIGTERM", collection.rows.size(),
               collection.cases);
    return 128 + outcome.stopped_by;
  }
  fmt::print("sweep done in {}: {} of {} cases in {}/sweep.csv, {}/sweep.h5{}\n",
             format_duration(outcome.seconds), collection.rows.size(), collection.cases, args.out,
             args.out,
             sweep.seeds.size() > 1 ? fmt::format(", {}/sweep_stats.csv", args.out) : "");
  std::fflush(stdout);
  for (const std::string& missing : collection.missing) fmt::print(stderr, "missing: {}\n", missing);
  return outcome.failed == 0 && collection.missing.empty() ? 0 : 1;
}

// All cases on this machine, `jobs` child processes of `threads` threads.
int run_all(const SweepArgs& args, const Sweep& sweep) {
  CaseSchedule schedule;
  schedule.threads = args.session.threads > 0 ? args.session.threads : 1;
  schedule.jobs = args.jobs > 0 ? args.jobs : default_jobs(schedule.threads);
  schedule.checkpoint_every = args.session.checkpoint_every;
  schedule.keep = args.session.keep;
  schedule.base_timeout = args.base_timeout;
  int done_before = 0;
  for (const SweepCase& c : sweep.cases) done_before += case_completed(sweep, args.out, c);
  fmt::print("sweep {}: {} cases ({} points x {} seeds, forked from {}), {} already completed; "
             "{} job{} x {} thread{}\n",
             args.file, sweep.cases.size(), sweep.points(), sweep.seeds.size(),
             sweep.fork_text(), done_before, schedule.jobs,
             schedule.jobs == 1 ? "" : "s", schedule.threads, schedule.threads == 1 ? "" : "s");
  std::fflush(stdout);
  const ScheduleOutcome outcome = run_cases({{&sweep, args.file, args.out}}, schedule);
  return report(args, sweep, outcome);
}

int sweep_command(const SweepArgs& args) {
  Sweep sweep;
  try {
    sweep = load_sweep(args.file);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  if (args.list) return list_cases(sweep);
  if (args.out.empty()) {
    fmt::print(stderr, "error: sweep needs --out DIR (or --list)\n");
    return 2;
  }
  try {
    return args.case_index >= 0 ? run_one(args, sweep) : run_all(args, sweep);
  } catch (const ConfigError& e) {  // a directory that holds another sweep
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

}  // namespace

Command add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run a sweep of any config keys (and seeds), each case forked from the deepest "
               "state it shares");
  cmd->add_option("sweep", args->file, "Sweep file (e.g. configs/sweep-amplitude.toml)")
      ->required();
  cmd->add_option("--out", args->out, "Sweep directory (created if missing)");
  cmd->add_flag("--list", args->list,
                "Print the cases (index, seed, varied keys, A_v, f_v, A_d, A_a); run nothing");
  cmd->add_option("--case", args->case_index,
                  "Run only case K in this process (a job-array task); makes or waits for the "
                  "shared state of its seed")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--jobs", args->jobs,
                  "Cases run at once on this machine (default: cores / threads)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--base-timeout", args->base_timeout,
                  "Seconds a case waits for another task to make its seed's point-A state")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_session_options(*cmd, args->session);
  return {cmd, [args] { return sweep_command(*args); }};
}

}  // namespace vt::cli
