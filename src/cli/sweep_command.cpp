// `vibrotriax sweep SWEEP.toml`: list the cases, run one (a job-array task),
// or run them all on this machine, --jobs at a time. Each case runs in a
// child process (this binary, `sweep --case K`), so a crash or a blow-up
// stays in its case, and the parent only schedules and reports.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/process_pool.hpp"
#include "cli/run_session.hpp"
#include "vibrotriax/json.hpp"
#include "vibrotriax/progress.hpp"
#include "vibrotriax/stop_signal.hpp"
#include "vibrotriax/sweep.hpp"
#include "vibrotriax/sweep_collect.hpp"
#include "vibrotriax/sweep_layout.hpp"
#include "vibrotriax/sweep_run.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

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

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

int list_cases(const Sweep& sweep) {
  const auto cases = sweep.cases();
  fmt::print("# {}: vary = {}, {} value{} x {} seed{} = {} cases\n", sweep.path,
             sweep_variable_name(sweep.vary), sweep.values.size(),
             sweep.values.size() == 1 ? "" : "s", sweep.seeds.size(),
             sweep.seeds.size() == 1 ? "" : "s", cases.size());
  fmt::print("# A_v [1/s], f_v [Hz], A_d = A_v / (2 pi f_v) [1], A_a = A_v 2 pi f_v [1/s^2]\n");
  fmt::print("{:<5} {:<6} {:<22} {:<22} {:<22} {}\n", "case", "seed", "A_v", "f_v", "A_d", "A_a");
  for (const SweepCase& c : cases)
    fmt::print("{:<5} {:<6} {:<22} {:<22} {:<22} {}\n", c.index, c.seed, c.amplitude, c.frequency,
               c.strain_amplitude(), c.acceleration_amplitude());
  return 0;
}

// One case in this process: what a job-array task runs.
int run_one(const SweepArgs& args, const Sweep& sweep) {
  const auto cases = sweep.cases();
  if (args.case_index >= static_cast<int>(cases.size())) {
    fmt::print(stderr, "error: --case {} is out of range: {} has cases 0 to {}\n", args.case_index,
               args.file, cases.size() - 1);
    return 2;
  }
  const SweepCase& c = cases[static_cast<std::size_t>(args.case_index)];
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

// The command line of the child process that runs case K.
std::vector<std::string> case_command(const SweepArgs& args, const SweepCase& c, int threads) {
  return {fs::read_symlink("/proc/self/exe").string(), "sweep", args.file, "--out", args.out,
          "--case", std::to_string(c.index), "--threads", std::to_string(threads),
          "--checkpoint-every", args.session.checkpoint_every, "--keep",
          std::to_string(args.session.keep), "--base-timeout",
          fmt::format("{}", args.base_timeout), "--quiet"};
}

std::string case_log(const SweepArgs& args, const SweepCase& c) {
  return (fs::path(args.out) / "logs" / fmt::format("case-{}.log", c.index)).string();
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// The cases still to run, the first case of each seed first: it makes that
// seed's base, so that the bases of all seeds run side by side.
std::vector<SweepCase> cases_to_run(const Sweep& sweep, const std::string& out, int& done) {
  std::vector<SweepCase> pending;
  for (const bool first_of_seed : {true, false})
    for (const SweepCase& c : sweep.cases())
      if ((c.value_index == 0) == first_of_seed) {
        if (case_completed(sweep, out, c))
          ++done;
        else
          pending.push_back(c);
      }
  return pending;
}

// The ETA of a sweep: the mean time of the cases whose base was ready when
// they started (their time is the case's alone), else the mean so far of
// everything.
class SweepClock {
 public:
  SweepClock(int jobs, std::size_t cases) : jobs_(jobs), cases_(cases) {}
  void ended(double seconds, bool base_was_ready) {
    ++finished_;
    if (base_was_ready) case_seconds_.push_back(seconds);
  }
  int finished() const { return finished_; }
  double eta(std::size_t left) const {
    double mean = seconds_since(start_) / finished_ * std::min(static_cast<double>(jobs_), static_cast<double>(cases_));
    if (!case_seconds_.empty()) {
      mean = 0.0;
      for (const double s : case_seconds_) mean += s;
      mean /= static_cast<double>(case_seconds_.size());
    }
    return mean * static_cast<double>(left) / jobs_;
  }
  double elapsed() const { return seconds_since(start_); }

 private:
  Clock::time_point start_ = Clock::now();
  int jobs_;
  std::size_t cases_;
  int finished_ = 0;
  std::vector<double> case_seconds_;
};

// What became of a case's process, for its progress line.
std::string outcome(const SweepArgs& args, const SweepCase& c, int code, int stopped_by) {
  if (code == 0) {
    try {
      const Json summary =
          read_json_file((fs::path(sweep_case_dir(args.out, c.index)) / "summary.json").string());
      return fmt::format("delta_phi = {:+.3f} deg", number_at(summary, {"delta_phi_deg"}));
    } catch (const JsonError& e) {
      return e.what();
    }
  }
  if (stopped_by != 0 && code == 128 + stopped_by) return "stopped after a checkpoint";
  return fmt::format("FAILED (exit {}): {}  [log: {}]", code, last_line(case_log(args, c)),
                     case_log(args, c));
}

// The final report; the exit code of the sweep.
int report(const SweepArgs& args, const Sweep& sweep, const SweepClock& clock, int failed,
           int stopped_by) {
  const SweepCollection collection = collect_sweep(args.out);
  if (stopped_by != 0) {
    fmt::print(stderr,
               "stopped by {} with {} of {} cases done: run the same command again to continue "
               "(finished cases are kept, stopped ones resume from their checkpoints)\n",
               stopped_by == SIGINT ? "SIGINT" : "SIGTERM", collection.rows.size(),
               collection.cases);
    return 128 + stopped_by;
  }
  fmt::print("sweep done in {}: {} of {} cases in {}/sweep.csv, {}/sweep.h5{}\n",
             format_duration(clock.elapsed()), collection.rows.size(), collection.cases, args.out,
             args.out,
             sweep.seeds.size() > 1 ? fmt::format(", {}/sweep_stats.csv", args.out) : "");
  std::fflush(stdout);
  for (const std::string& missing : collection.missing) fmt::print(stderr, "missing: {}\n", missing);
  return failed == 0 && collection.missing.empty() ? 0 : 1;
}

// Starts cases while the pool has room: those whose base is ready, or of a
// seed no running case is making. Remembers which started with their base
// ready: their time is the case's alone.
void launch_ready(const SweepArgs& args, const std::vector<SweepCase>& cases,
                  std::vector<SweepCase>& pending, ProcessPool& pool,
                  std::vector<bool>& base_ready, int threads) {
  while (!pool.full()) {
    const std::vector<int> running = pool.tags();
    const auto next = std::find_if(pending.begin(), pending.end(), [&](const SweepCase& c) {
      return fs::exists(sweep_point_a(args.out, c.seed)) ||
             std::none_of(running.begin(), running.end(), [&](int k) {
               return cases[static_cast<std::size_t>(k)].seed == c.seed;
             });
    });
    if (next == pending.end()) return;
    const auto k = static_cast<std::size_t>(next->index);
    base_ready[k] = fs::exists(sweep_point_a(args.out, next->seed));
    pool.launch(case_command(args, *next, threads), case_log(args, *next), next->index);
    if (!base_ready[k])
      fmt::print("seed {}: case {} makes or finds the base run in {}\n", next->seed, next->index,
                 sweep_base_dir(args.out, next->seed));
    pending.erase(next);
  }
}

// All cases on this machine, `jobs` child processes of `threads` threads.
int run_all(const SweepArgs& args, const Sweep& sweep) {
  const int threads = args.session.threads > 0 ? args.session.threads : 1;
  const int jobs = args.jobs > 0 ? args.jobs
                                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) /
                                                   threads);
  int done_before = 0;
  std::vector<SweepCase> pending;
  try {
    write_case_list(sweep, args.out);
    pending = cases_to_run(sweep, args.out, done_before);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  fs::create_directories(fs::path(args.out) / "logs");
  fmt::print("sweep {}: {} cases ({} values x {} seeds), {} already completed; {} job{} x {} "
             "thread{}\n",
             args.file, sweep.cases().size(), sweep.values.size(), sweep.seeds.size(),
             done_before, jobs, jobs == 1 ? "" : "s", threads, threads == 1 ? "" : "s");
  std::fflush(stdout);

  install_stop_handlers();
  const std::vector<SweepCase> cases = sweep.cases();
  const std::size_t to_run = pending.size();
  std::vector<bool> base_ready(cases.size());
  ProcessPool pool(jobs);
  SweepClock clock(jobs, to_run);
  int failed = 0, stopped_by = 0;
  while (!pending.empty() || !pool.empty()) {
    if (const int sig = stop_signal(); sig != 0 && stopped_by == 0) {
      stopped_by = sig;
      pending.clear();
      pool.signal_all(sig);  // each writes a checkpoint and exits
    }
    launch_ready(args, cases, pending, pool, base_ready, threads);
    const auto ended = pool.reap(std::chrono::milliseconds(50));
    if (!ended) continue;
    const SweepCase& c = cases[static_cast<std::size_t>(ended->tag)];
    clock.ended(ended->seconds, base_ready[static_cast<std::size_t>(c.index)]);
    if (ended->code != 0 && !(stopped_by != 0 && ended->code == 128 + stopped_by)) ++failed;
    fmt::print("[{}/{}] {}: {} in {}; ETA {}\n", clock.finished(), to_run, c.name(),
               outcome(args, c, ended->code, stopped_by), format_duration(ended->seconds),
               format_duration(clock.eta(pending.size() + pool.tags().size())));
    std::fflush(stdout);
  }
  return report(args, sweep, clock, failed, stopped_by);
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
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

}  // namespace

Command add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run a sweep of vibration amplitudes or frequencies (and seeds) from point A");
  cmd->add_option("sweep", args->file, "Sweep file (e.g. configs/sweep-amplitude.toml)")
      ->required();
  cmd->add_option("--out", args->out, "Sweep directory (created if missing)");
  cmd->add_flag("--list", args->list, "Print the cases (index, seed, A_v, f_v, A_d, A_a); run nothing");
  cmd->add_option("--case", args->case_index,
                  "Run only case K in this process (a job-array task); makes or waits for the "
                  "point-A state of its seed")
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
