#include "study/sweep_run.hpp"

#include <chrono>
#include <filesystem>
#include <functional>
#include <thread>

#include <fmt/format.h>

#include "base/stop_signal.hpp"
#include "checkpoint/checkpoint_store.hpp"
#include "study/sweep_layout.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

// Continues the run in `dir` from its newest valid checkpoint when it holds
// one of `config` (a run stopped by a signal or killed); anything else
// starts afresh in a cleaned directory.
RunSummary resume_or_start(const std::string& dir, const Config& config, RunOptions options,
                           const std::function<RunSummary(const RunOptions&)>& start) {
  options.out_dir = dir;
  if (fs::exists(fs::path(dir) / "results.h5") && fs::exists(fs::path(dir) / "checkpoints")) {
    try {
      std::vector<std::string> skipped;
      Checkpoint checkpoint = read_checkpoint(CheckpointStore::newest_valid(dir, skipped));
      if (checkpoint.config == config) return resume_experiment(std::move(checkpoint), options);
    } catch (const CheckpointError&) {
      // nothing valid to continue from
    }
  }
  for (const char* name : {"results.h5", "summary.json", "checkpoints", "snapshots.h5",
                           "snapshots.xdmf"})
    fs::remove_all(fs::path(dir) / name);
  fs::create_directories(dir);
  return start(options);
}

// Whether the base of a seed has done what its cases need: the state at
// the end of compaction, or the whole run to point A and past it.
bool base_done(const Sweep& sweep, const std::string& base_dir, const std::string& state) {
  return sweep.base_stops_at_fork() ? fs::exists(state) : run_completed(base_dir);
}

}  // namespace

namespace {

// Makes a state that concurrent tasks share, once: whoever holds
// `lock_path` runs `make` (which makes, resumes or finishes it) unless
// `done`; the others return as soon as `state` exists, polling at most
// `timeout` seconds. `what` names the state in the log.
template <class Done, class Make>
void make_once(const std::string& lock_path, const std::string& state, Done done, Make make,
               double timeout, std::FILE* log, const std::string& what) {
  const auto start = std::chrono::steady_clock::now();
  bool said_waiting = false;
  while (true) {
    if (done()) return;
    const bool have_state = fs::exists(state);
    const FileLock lock(lock_path);
    if (lock.held()) {
      make(have_state);
      return;
    }
    // Another task holds the lock and is making the state, or finishing
    // what comes after it, which this case does not need.
    if (have_state) return;
    if (const int sig = stop_signal(); sig != 0)
      throw std::runtime_error(fmt::format("stopped by signal {} while waiting for {}", sig, state));
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (waited > timeout)
      throw std::runtime_error(fmt::format(
          "waited {:.0f} s for {}, which another task is making (it holds {}); raise "
          "--base-timeout",
          waited, state, lock_path));
    if (!said_waiting && log != nullptr) fmt::print(log, "{}: waiting for another task to make {}\n", what, state);
    said_waiting = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

}  // namespace

std::string ensure_fork_state(const Sweep& sweep, const std::string& out, std::int64_t seed,
                              const RunOptions& options, double timeout, std::FILE* log) {
  const std::string base_dir = sweep_base_dir(out, seed);
  const std::string state = sweep_fork_state(sweep, out, seed);
  const Config config = sweep.base_config(seed);
  RunOptions base_options = options;
  if (sweep.fork_stage >= 0)
    base_options.stop_after_stage = sweep.fork_stage;
  else if (sweep.base_stops_at_fork())
    base_options.stop_at = sweep.fork_point;
  const std::string what = !sweep.base_stops_at_fork() ? "phases 1-2, then shear past A"
                           : sweep.fork_point == ProtocolPoint::EndOfCompaction
                               ? "the compaction"
                               : "its stages to " + sweep.fork_text();
  fs::create_directories(base_dir);
  const std::string lock_path = (fs::path(base_dir).parent_path() / "base.lock").string();
  const auto done = [&] {
    if (!base_done(sweep, base_dir, state)) return false;
    check_same_config(base_dir, config);
    return true;
  };
  make_once(lock_path, state, done, [&](bool have_state) {
    // Ours to make (or, after a crash, to resume or finish: the shear past
    // A is the reference curve without vibration).
    check_same_config(base_dir, config);
    if (log != nullptr)
      fmt::print(log, "seed {}: {} the base run in {} ({})\n", seed,
                 have_state ? "finishing" : "making", base_dir, what);
    resume_or_start(base_dir, config, base_options,
                    [&](const RunOptions& o) { return run_experiment(config, o); });
  }, timeout, log, fmt::format("seed {}", seed));
  return state;
}

std::string ensure_point_a(const Sweep& sweep, const std::string& out, const SweepCase& c,
                           const RunOptions& options, double timeout, std::FILE* log) {
  const std::string compacted = ensure_fork_state(sweep, out, c.seed, options, timeout, log);
  const Config config = sweep.shear_config(c);
  const std::string dir = sweep_point_a_dir(out, c.seed, config);
  const std::string state = (fs::path(dir) / "checkpoints" / "point-A.h5").string();
  RunOptions shear_options = options;
  shear_options.stop_at = ProtocolPoint::PointA;
  fs::create_directories(dir);
  const auto done = [&] {
    if (!fs::exists(state)) return false;
    check_same_config(dir, config);
    return true;
  };
  make_once(dir + ".lock", state, done, [&](bool) {
    check_same_config(dir, config);
    if (log != nullptr)
      fmt::print(log, "seed {}: making the shear to point A in {} (shared by the cases of its "
                      "shear keys' values)\n", c.seed, dir);
    resume_or_start(dir, config, shear_options, [&](const RunOptions& o) {
      return fork_experiment(read_checkpoint(compacted), config, o);
    });
  }, timeout, log, fmt::format("seed {}", c.seed));
  return state;
}

bool case_completed(const Sweep& sweep, const std::string& out, const SweepCase& c) {
  const std::string dir = sweep_case_dir(out, c.index);
  if (!run_completed(dir)) return false;
  check_same_config(dir, sweep.case_config(c));
  return true;
}

RunSummary run_case(const Sweep& sweep, const std::string& out, const SweepCase& c,
                    const RunOptions& options, double base_timeout, std::FILE* log) {
  const Config config = sweep.case_config(c);
  const std::string dir = sweep_case_dir(out, c.index);
  check_same_config(dir, config);
  if (sweep.fork_point == ProtocolPoint::Start)
    return resume_or_start(dir, config, options,
                           [&](const RunOptions& o) { return run_experiment(config, o); });
  const std::string state = sweep.shares_point_a()
                                ? ensure_point_a(sweep, out, c, options, base_timeout, log)
                                : ensure_fork_state(sweep, out, c.seed, options, base_timeout, log);
  return resume_or_start(dir, config, options, [&](const RunOptions& o) {
    return fork_experiment(read_checkpoint(state), config, o);
  });
}

}  // namespace vt
