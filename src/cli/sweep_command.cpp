// `vibrotriax sweep SWEEP.toml`: list the cases, run one (a job-array task),
// or run them all on this machine, --jobs at a time. Each case runs in a
// child process (this binary, `sweep --case K`), so a crash or a blow-up
// stays in its case, and the parent only schedules and reports.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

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
#include "cli/run_session.hpp"
#include "vibrotriax/json_reader.hpp"
#include "vibrotriax/progress.hpp"
#include "vibrotriax/stop_signal.hpp"
#include "vibrotriax/sweep.hpp"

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

// A child process running `sweep FILE --out DIR --case K`, its output in
// DIR/logs/case-K.log.
struct Task {
  pid_t pid = -1;
  SweepCase c;
  Clock::time_point started;
  bool base_ready = false;  // its point-A existed at launch: its time is the case's alone
  std::string log;
};

Task launch(const SweepArgs& args, const std::string& exe, const SweepCase& c, int threads) {
  Task task;
  task.c = c;
  task.started = Clock::now();
  task.base_ready = fs::exists(sweep_point_a(args.out, c.seed));
  task.log = (fs::path(args.out) / "logs" / fmt::format("case-{}.log", c.index)).string();
  // Everything is prepared before fork(): only async-signal-safe calls in between.
  std::vector<std::string> argv_text = {
      exe, "sweep", args.file, "--out", args.out, "--case", std::to_string(c.index),
      "--threads", std::to_string(threads), "--checkpoint-every", args.session.checkpoint_every,
      "--keep", std::to_string(args.session.keep), "--base-timeout",
      fmt::format("{}", args.base_timeout), "--quiet"};
  std::vector<char*> argv;
  argv.reserve(argv_text.size() + 1);
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int log_fd = ::open(task.log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (log_fd < 0 || null_fd < 0) throw std::runtime_error("cannot open " + task.log);
  task.pid = ::fork();
  if (task.pid == 0) {
    ::dup2(null_fd, 0);
    ::dup2(log_fd, 1);
    ::dup2(log_fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(log_fd);
  ::close(null_fd);
  if (task.pid < 0) throw std::runtime_error("fork failed");
  return task;
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// All cases on this machine, `jobs` processes of `threads` threads.
int run_all(const SweepArgs& args, const Sweep& sweep) {
  const int threads = args.session.threads > 0 ? args.session.threads : 1;
  const int jobs = args.jobs > 0 ? args.jobs
                                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) /
                                                   threads);
  const auto cases = sweep.cases();
  // The first case of each seed goes first: it makes that seed's base, so
  // the bases of all seeds run side by side.
  std::vector<SweepCase> pending;
  int done_before = 0;
  try {
    write_case_list(sweep, args.out);
    for (const bool first_of_seed : {true, false})
      for (const SweepCase& c : cases)
        if ((c.value_index == 0) == first_of_seed) {
          if (case_completed(sweep, args.out, c))
            ++done_before;
          else
            pending.push_back(c);
        }
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  fs::create_directories(fs::path(args.out) / "logs");
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  fmt::print("sweep {}: {} cases ({} values x {} seeds), {} already completed; {} job{} x {} "
             "thread{}\n",
             args.file, cases.size(), sweep.values.size(), sweep.seeds.size(), done_before, jobs,
             jobs == 1 ? "" : "s", threads, threads == 1 ? "" : "s");
  std::fflush(stdout);

  install_stop_handlers();
  const auto start = Clock::now();
  const std::size_t to_run = pending.size();
  std::vector<Task> running;
  std::vector<double> case_seconds;  // of cases whose base was ready
  int finished = 0, failed = 0, stopped_by = 0;
  while (!pending.empty() || !running.empty()) {
    if (const int sig = stop_signal(); sig != 0 && stopped_by == 0) {
      stopped_by = sig;
      pending.clear();
      for (const Task& t : running) ::kill(t.pid, sig);  // each writes a checkpoint and exits
    }
    // Cases whose base is ready, or of a seed no running task is making.
    while (static_cast<int>(running.size()) < jobs) {
      auto next = std::find_if(pending.begin(), pending.end(), [&](const SweepCase& c) {
        return fs::exists(sweep_point_a(args.out, c.seed)) ||
               std::none_of(running.begin(), running.end(),
                            [&](const Task& t) { return t.c.seed == c.seed; });
      });
      if (next == pending.end()) break;
      running.push_back(launch(args, exe, *next, threads));
      if (!running.back().base_ready)
        fmt::print("seed {}: case {} makes or finds the base run in {}\n", next->seed,
                   next->index, sweep_base_dir(args.out, next->seed));
      pending.erase(next);
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    const auto it = std::find_if(running.begin(), running.end(),
                                 [&](const Task& t) { return t.pid == pid; });
    if (it == running.end()) continue;
    const Task task = *it;
    running.erase(it);
    ++finished;
    const double seconds = seconds_since(task.started);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::string outcome;
    if (code == 0) {
      if (task.base_ready) case_seconds.push_back(seconds);
      try {
        const JsonValue summary = read_json_file(
            (fs::path(sweep_case_dir(args.out, task.c.index)) / "summary.json").string());
        outcome = fmt::format("delta_phi = {:+.3f} deg", summary.number_at({"delta_phi_deg"}));
      } catch (const JsonError& e) {
        outcome = e.what();
      }
    } else if (stopped_by != 0 && code == 128 + stopped_by) {
      outcome = "stopped after a checkpoint";
    } else {
      ++failed;
      outcome = fmt::format("FAILED (exit {}): {}  [log: {}]", code, last_line(task.log), task.log);
    }
    // Case times once the bases are made, else the mean so far of everything.
    const std::size_t left = pending.size() + running.size();
    double mean = seconds_since(start) / finished * std::min(jobs, static_cast<int>(to_run));
    if (!case_seconds.empty()) {
      mean = 0.0;
      for (const double s : case_seconds) mean += s;
      mean /= static_cast<double>(case_seconds.size());
    }
    fmt::print("[{}/{}] {}: {} in {}; ETA {}\n", finished, to_run, task.c.name(), outcome,
               format_duration(seconds),
               format_duration(mean * static_cast<double>(left) / jobs));
    std::fflush(stdout);
  }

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
             format_duration(seconds_since(start)), collection.rows.size(), collection.cases,
             args.out, args.out,
             sweep.seeds.size() > 1 ? fmt::format(", {}/sweep_stats.csv", args.out) : "");
  std::fflush(stdout);
  for (const std::string& missing : collection.missing) fmt::print(stderr, "missing: {}\n", missing);
  return failed == 0 && collection.missing.empty() ? 0 : 1;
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
