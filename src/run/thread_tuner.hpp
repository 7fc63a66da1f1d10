// The thread count of a run, chosen window by window while it runs. The
// results do not depend on it (every sum has a fixed order), so it may
// change between any two steps; what it changes is the time. When other
// work shares the cores, fewer threads are often faster (a descheduled
// thread stalls the others at every barrier of every step), and a small
// specimen may run faster on fewer threads anyway. So the tuner times
// windows of steps and, now and then, runs one window at a neighbouring
// count (half the current one, or twice it up to the budget), keeping that
// count when it ran clearly faster. Windows far slower than the recent ones
// at the same count are counted as time the machine took away.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace vt {

// How many threads a run may use, and whether the tuner may use fewer.
struct ThreadPlan {
  int threads = 1;
  bool tuned = false;    // false: the user fixed the count (--threads, OMP_NUM_THREADS)
  std::string source;    // what set `threads`, as the banner says it
};

// What the machine did to a run, for summary.json's "host".
struct ThreadReport {
  int threads_final = 1;
  int switches = 0;               // changes of the thread count
  double oversubscribed_seconds = 0.0;  // wall time lost in windows far slower than their peers
  bool noted = false;             // the note was given
};

class ThreadTuner {
 public:
  using Clock = std::chrono::steady_clock;
  // Sets the plan's count for the steps to come.
  explicit ThreadTuner(const ThreadPlan& plan, Clock::time_point start = Clock::now());

  // After each step, at `now`; may change the count for the next ones.
  // Returns a note to print, once per run, when the machine was found busy
  // or fewer threads faster ("" otherwise).
  std::string after_step(Clock::time_point now = Clock::now());
  // A stage ended: its steps cost differently from the next one's, so the
  // windows so far compare with nothing to come.
  void stage_changed(Clock::time_point now = Clock::now());
  // The window so far held something else than steps (a checkpoint
  // written): it is started again, unjudged.
  void discard_window(Clock::time_point now = Clock::now());

  int threads() const { return current_; }
  const ThreadReport& report() const { return report_; }

  // A window lasts at least this long and this many steps.
  static constexpr double kWindowSeconds = 0.05;
  static constexpr std::int64_t kWindowSteps = 16;
  // A count is kept when its window ran this much faster than the recent
  // ones at the current count; a window this much slower than them is busy.
  static constexpr double kFaster = 0.9, kBusy = 1.5;

 private:
  void end_window(double seconds_per_step);
  void use(int threads);
  static double median(std::vector<double> windows);

  ThreadPlan plan_;
  int current_ = 1;
  int probing_ = 0;                       // the count of the window now running, if a probe
  bool probe_down_next_ = true;
  std::int64_t windows_until_probe_ = 2;  // a first probe early: most runs are short
  std::int64_t probe_interval_ = 4;
  // Seconds per step of the last windows at current_, and of the busy
  // spell going on (windows far slower than those).
  std::vector<double> recent_, spell_;
  Clock::time_point window_start_;
  std::int64_t window_steps_ = 0;
  ThreadReport report_;
  std::string note_;
};

}  // namespace vt
