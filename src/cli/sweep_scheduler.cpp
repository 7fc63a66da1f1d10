#include "cli/sweep_scheduler.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include <fmt/format.h>

#include "base/process_pool.hpp"
#include "base/progress.hpp"
#include "base/stop_signal.hpp"
#include "base/thread_budget.hpp"
#include "io/json.hpp"
#include "study/sweep_layout.hpp"
#include "study/sweep_run.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A case of one of the tasks, and the base it needs (none at the start).
struct Job {
  const SweepTask* task;
  SweepCase c;
  std::string base;   // the base directory, resolved: one for sweeps that share it
  std::string state;  // the base's state the case forks from; empty: none
};

std::string case_log(const Job& job) {
  return (fs::path(job.task->out) / "logs" / fmt::format("case-{}.log", job.c.index)).string();
}

std::string label(const Job& job, bool several) {
  return several ? fmt::format("{}: {}", fs::path(job.task->out).filename().string(), job.c.name())
                 : job.c.name();
}

// The command line of the child process that runs the case.
std::vector<std::string> case_command(const Job& job, const CaseSchedule& s) {
  return {fs::read_symlink("/proc/self/exe").string(), "sweep", job.task->file, "--out",
          job.task->out, "--case", std::to_string(job.c.index), "--threads",
          std::to_string(s.threads), "--checkpoint-every", s.checkpoint_every, "--keep",
          std::to_string(s.keep), "--base-timeout", fmt::format("{}", s.base_timeout), "--quiet"};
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
std::vector<Job> jobs_to_run(const std::vector<SweepTask>& tasks, int& done) {
  std::vector<Job> pending;
  for (const bool first_of_seed : {true, false})
    for (const SweepTask& task : tasks)
      for (const SweepCase& c : task.sweep->cases)
        if ((c.point == 0) == first_of_seed) {
          if (case_completed(*task.sweep, task.out, c)) {
            ++done;
            continue;
          }
          Job job{&task, c, "", sweep_fork_state(*task.sweep, task.out, c.seed)};
          if (!job.state.empty())
            job.base = fs::weakly_canonical(sweep_base_dir(task.out, c.seed)).string();
          pending.push_back(std::move(job));
        }
  return pending;
}

// The ETA of the schedule: the mean time of the cases whose base was ready
// when they started (their time is the case's alone), else the mean so far
// of everything.
class ScheduleClock {
 public:
  ScheduleClock(int jobs, std::size_t cases) : jobs_(jobs), cases_(cases) {}
  void ended(double seconds, bool base_was_ready) {
    ++finished_;
    if (base_was_ready) case_seconds_.push_back(seconds);
  }
  int finished() const { return finished_; }
  double eta(std::size_t left) const {
    double mean = seconds_since(start_) / finished_ *
                  std::min(static_cast<double>(jobs_), static_cast<double>(cases_));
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
std::string outcome(const Job& job, int code, int stopped_by) {
  if (code == 0) {
    try {
      const Json summary = read_json_file(
          (fs::path(sweep_case_dir(job.task->out, job.c.index)) / "summary.json").string());
      return fmt::format("delta_phi = {:+.3f} deg", number_at(summary, {"delta_phi_deg"}));
    } catch (const JsonError& e) {
      return e.what();
    }
  }
  if (stopped_by != 0 && code == 128 + stopped_by) return "stopped after a checkpoint";
  return fmt::format("FAILED (exit {}): {}  [log: {}]", code, last_line(case_log(job)),
                     case_log(job));
}

bool base_ready(const Job& job) { return job.state.empty() || fs::exists(job.state); }

// Starts cases while the pool has room: those whose base is ready, or whose
// base no running case is making. Remembers which started with their base
// ready: their time is the case's alone.
void launch_ready(const std::vector<Job>& jobs, std::vector<std::size_t>& pending,
                  ProcessPool& pool, std::vector<bool>& ready_at_start, const CaseSchedule& s,
                  bool several) {
  while (!pool.full()) {
    const std::vector<int> running = pool.tags();
    const auto next = std::find_if(pending.begin(), pending.end(), [&](std::size_t k) {
      return base_ready(jobs[k]) || std::none_of(running.begin(), running.end(), [&](int r) {
               return jobs[static_cast<std::size_t>(r)].base == jobs[k].base;
             });
    });
    if (next == pending.end()) return;
    const Job& job = jobs[*next];
    ready_at_start[*next] = base_ready(job);
    pool.launch(case_command(job, s), case_log(job), static_cast<int>(*next));
    if (!ready_at_start[*next])
      fmt::print("seed {}: {} makes or finds the base run in {}\n", job.c.seed, label(job, several),
                 job.base);
    pending.erase(next);
  }
}

}  // namespace

int default_jobs(int threads) {
  return std::max(1, thread_budget().threads / std::max(1, threads));
}

ScheduleOutcome run_cases(const std::vector<SweepTask>& tasks, const CaseSchedule& s) {
  ScheduleOutcome result;
  for (const SweepTask& task : tasks) {
    write_case_list(*task.sweep, task.out);
    fs::create_directories(fs::path(task.out) / "logs");
  }
  const std::vector<Job> jobs = jobs_to_run(tasks, result.done_before);
  result.to_run = static_cast<int>(jobs.size());
  const bool several = tasks.size() > 1;

  install_stop_handlers();
  std::vector<std::size_t> pending(jobs.size());
  for (std::size_t k = 0; k < jobs.size(); ++k) pending[k] = k;
  std::vector<bool> ready_at_start(jobs.size());
  ProcessPool pool(s.jobs);
  ScheduleClock clock(s.jobs, jobs.size());
  while (!pending.empty() || !pool.empty()) {
    if (const int sig = stop_signal(); sig != 0 && result.stopped_by == 0) {
      result.stopped_by = sig;
      pending.clear();
      pool.signal_all(sig);  // each writes a checkpoint and exits
    }
    launch_ready(jobs, pending, pool, ready_at_start, s, several);
    const auto ended = pool.reap(std::chrono::milliseconds(50));
    if (!ended) continue;
    const auto k = static_cast<std::size_t>(ended->tag);
    clock.ended(ended->seconds, ready_at_start[k]);
    if (ended->code != 0 && !(result.stopped_by != 0 && ended->code == 128 + result.stopped_by))
      ++result.failed;
    fmt::print("[{}/{}] {}: {} in {}; ETA {}\n", clock.finished(), jobs.size(),
               label(jobs[k], several), outcome(jobs[k], ended->code, result.stopped_by),
               format_duration(ended->seconds),
               format_duration(clock.eta(pending.size() + pool.tags().size())));
    std::fflush(stdout);
  }
  result.seconds = clock.elapsed();
  return result;
}

}  // namespace vt::cli
