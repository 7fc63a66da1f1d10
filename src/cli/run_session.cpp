#include "cli/run_session.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include "base/stop_signal.hpp"
#include "base/thread_budget.hpp"
#include "base/wait_policy.hpp"

namespace vt::cli {

ThreadPlan thread_plan(int requested) {
  if (requested > 0) return {requested, false, "--threads"};
  const ThreadBudget budget = thread_budget();
  // OMP_NUM_THREADS is the user's word too: kept as it is.
  const bool users = budget.source.starts_with("OMP_NUM_THREADS");
  return {budget.threads, !users, budget.source};
}

void add_session_options(CLI::App& cmd, SessionArgs& args) {
  cmd.add_option("--threads", args.threads,
                 "OpenMP threads, fixed (default: the CPUs this process may use, fewer while "
                 "fewer run faster)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--checkpoint-every", args.checkpoint_every,
                 "Periodic checkpoints: wall-clock time (600, 600s, 10min, 2h), steps "
                 "(20000steps), simulated time (0.05sim) or 'never'; stage ends always get one")
      ->capture_default_str();
  cmd.add_option("--keep", args.keep, "Periodic checkpoints to keep")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag("--quiet", args.quiet, "No progress output");
  // Hidden: for the fault-injection tests only.
  cmd.add_option("--inject-nan", args.inject_nan, "STEP:ID: make particle ID's velocity NaN")
      ->group("");
  cmd.add_flag("--profile", args.profile,
               "Print the time spent in each stage of the step (also in summary.json)");
}

namespace {

// Why nothing can be written into `dir` ("" if something can): tried with a
// real file, since neither the mode bits (root ignores them) nor access()
// tell the whole story (read-only mounts, ACLs, quotas).
std::string unwritable_reason(const std::string& dir) {
  const std::string probe =
      (std::filesystem::path(dir) / fmt::format(".vibrotriax-probe-{}", ::getpid())).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) return std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return "";
}

}  // namespace

int run_session(const SessionArgs& args, const std::string& out_dir, double log_interval,
                const std::function<RunSummary(const RunOptions&)>& run,
                const std::function<std::string()>& report) {
  RunOptions options;
  try {
    options.checkpoints = CheckpointSchedule::parse(args.checkpoint_every);
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  if (!args.inject_nan.empty() &&
      std::sscanf(args.inject_nan.c_str(), "%ld:%ld", &options.fault.nan_step,
                  &options.fault.nan_particle) != 2) {
    fmt::print(stderr, "error: --inject-nan expects STEP:ID, got '{}'\n", args.inject_nan);
    return 2;
  }
  if (!args.inject_nan.empty() && options.fault.nan_step < 1) {
    fmt::print(stderr, "error: --inject-nan {}: STEP must be at least 1\n", args.inject_nan);
    return 2;
  }
  // An existing directory that cannot be written to is bad input, found
  // here rather than as a failed run when results.h5 is first created.
  // (A directory that does not exist yet is made by the run, which reports
  // a failure to make it.)
  std::error_code exists_error;
  if (const std::string why = std::filesystem::is_directory(out_dir, exists_error)
                                  ? unwritable_reason(out_dir)
                                  : "";
      !why.empty()) {
    fmt::print(stderr, "error: cannot write into the output directory {}: {}\n", out_dir, why);
    return 2;
  }
  options.threads = thread_plan(args.threads);
  install_stop_handlers();
  Progress progress(stdout, Progress::is_terminal(stdout), log_interval, !args.quiet);
  options.out_dir = out_dir;
  options.progress = &progress;
  options.keep_checkpoints = args.keep;
  if (!args.quiet)
    fmt::print("threads: {} ({}{}); waiting threads: {}\n", options.threads.threads,
               options.threads.source,
               options.threads.tuned && options.threads.threads > 1 ? ", fewer while fewer run faster"
                                                                      : "",
               wait_policy_description());
  try {
    const RunSummary summary = run(options);
    if (report)
      fmt::print("{}", report());
    else
      fmt::print("{}{}results: {}/results.h5, {}/summary.json\n", summary.to_text(),
                 args.profile ? summary.profile_text() : "", out_dir, out_dir);
    return 0;
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const CheckpointError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const Interrupted& e) {
    fmt::print(stderr,
               "\nstopped by {} after writing {}\n  continue with: vibrotriax resume {}\n",
               e.signal == SIGINT ? "SIGINT" : "SIGTERM", e.checkpoint, out_dir);
    return 128 + e.signal;
  } catch (const BlowUp& e) {
    fmt::print(stderr, "\nerror: {}\n  the samples recorded so far are in {}/results.h5\n",
               e.what(), out_dir);
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "\nerror: {}\n", e.what());
    return 1;
  }
}

}  // namespace vt::cli
