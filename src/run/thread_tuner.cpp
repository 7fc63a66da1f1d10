#include "run/thread_tuner.hpp"

#include <omp.h>

#include <algorithm>

#include <fmt/format.h>

namespace vt {

namespace {

constexpr std::ptrdiff_t kRecentWindows = 9;
constexpr std::int64_t kLongestProbeInterval = 64;  // windows: about 3 s
constexpr std::int64_t kLongestSpell = 40;          // windows: about 2 s

}  // namespace

ThreadTuner::ThreadTuner(const ThreadPlan& plan, Clock::time_point start)
    : plan_(plan), window_start_(start) {
  // No count: OpenMP's as it is (a library caller's), and fixed.
  if (plan_.threads > 0) {
    use(plan_.threads);
  } else {
    current_ = plan_.threads = omp_get_max_threads();
    plan_.tuned = false;
  }
  report_.threads_final = current_;
}

void ThreadTuner::use(int threads) {
  current_ = threads;
  omp_set_num_threads(threads);
}

double ThreadTuner::median(std::vector<double> windows) {
  std::nth_element(windows.begin(),
                   windows.begin() + static_cast<std::ptrdiff_t>(windows.size() / 2),
                   windows.end());
  return windows[windows.size() / 2];
}

std::string ThreadTuner::after_step(Clock::time_point now) {
  ++window_steps_;
  if (window_steps_ < kWindowSteps) return "";
  const double seconds = std::chrono::duration<double>(now - window_start_).count();
  if (seconds < kWindowSeconds) return "";
  end_window(seconds / static_cast<double>(window_steps_));
  window_start_ = now;
  window_steps_ = 0;
  std::string note;
  note.swap(note_);
  return note;
}

void ThreadTuner::stage_changed(Clock::time_point now) {
  recent_.clear();
  discard_window(now);
}

void ThreadTuner::discard_window(Clock::time_point now) {
  if (probing_ != 0) use(current_);
  probing_ = 0;
  window_start_ = now;
  window_steps_ = 0;
}

void ThreadTuner::end_window(double seconds_per_step) {
  // What a window at the current count costs now: the busy spell's windows
  // while one lasts, else the recent ones.
  const std::vector<double>& now = spell_.empty() ? recent_ : spell_;
  if (probing_ != 0) {
    const int probed = probing_, before = current_;
    probing_ = 0;
    if (!now.empty() && seconds_per_step < kFaster * median(now)) {
      use(probed);
      recent_.assign(1, seconds_per_step);
      spell_.clear();
      ++report_.switches;
      report_.threads_final = current_;
      probe_interval_ = 4;
      if (!report_.noted && probed < before) {
        report_.noted = true;
        note_ = fmt::format(
            "note: {} thread{} ran faster than {} here (other work shares these cores, or the "
            "specimen is small for them); going on with {} (--threads fixes the count)",
            probed, probed == 1 ? "" : "s", before, probed);
      }
    } else {
      use(current_);
      probe_interval_ = std::min(2 * probe_interval_, kLongestProbeInterval);
    }
    windows_until_probe_ = probe_interval_;
    return;
  }
  if (recent_.size() >= 5 && seconds_per_step > kBusy * median(recent_)) {
    // A busy spell, measured against the steps before it.
    const double usual = median(recent_);
    report_.oversubscribed_seconds += (seconds_per_step - usual) * static_cast<double>(window_steps_);
    if (!report_.noted) {
      report_.noted = true;
      note_ = fmt::format(
          "note: steps ran {:.1f}x slower than a moment before: other work is using these "
          "cores{}",
          seconds_per_step / usual,
          plan_.tuned ? "; fewer threads will be tried" : "; a smaller --threads may be faster");
    }
    spell_.push_back(seconds_per_step);
    // One that lasts is the new cost of a step (a denser specimen, a
    // machine busy for good): the reference moves.
    if (static_cast<std::int64_t>(spell_.size()) >= kLongestSpell) {
      recent_.assign(spell_.end() - kRecentWindows, spell_.end());
      spell_.clear();
    }
  } else {
    spell_.clear();
    recent_.push_back(seconds_per_step);
    if (std::ssize(recent_) > kRecentWindows) recent_.erase(recent_.begin());
  }
  if (!plan_.tuned || --windows_until_probe_ > 0) return;
  // A neighbouring count for the next window: down and up in turn.
  const int down = current_ / 2, up = std::min(2 * current_, plan_.threads);
  const bool can_down = down >= 1 && down < current_, can_up = up > current_;
  if (!can_down && !can_up) return;
  const bool go_down = can_down && (probe_down_next_ || !can_up);
  probe_down_next_ = !go_down;
  probing_ = go_down ? down : up;
  omp_set_num_threads(probing_);
}

}  // namespace vt
