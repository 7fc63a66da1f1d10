// Progress reporting for long runs: a live line with an ETA on a terminal,
// plain periodic log lines otherwise (files, CI, batch schedulers).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace vt {

class Progress {
 public:
  // `interactive`: redraw one line in place; otherwise print a line every
  // `log_interval` seconds. `enabled = false` prints nothing.
  Progress(std::FILE* out, bool interactive, double log_interval, bool enabled = true);

  void begin(const std::string& stage);
  // fraction in [0, 1], or negative when the end is not known in advance
  // (then no ETA); `detail` is appended (e.g. stress error).
  void update(double fraction, const std::string& detail);
  void end(const std::string& detail);
  // A line of its own (a note about the run), between the progress lines.
  void note(const std::string& text);

  // Whether a terminal is attached to `out`.
  static bool is_terminal(std::FILE* out);

 private:
  using Clock = std::chrono::steady_clock;
  std::FILE* out_;
  bool interactive_, enabled_;
  double log_interval_;
  std::string stage_;
  Clock::time_point stage_start_, last_print_;
};

// "1 h 02 min", "3 min 05 s", "12.3 s".
std::string format_duration(double seconds);

}  // namespace vt
