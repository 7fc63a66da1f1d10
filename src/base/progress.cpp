#include "base/progress.hpp"

#include <cmath>

#include <fmt/format.h>
#include <unistd.h>

namespace vt {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  if (seconds < 60) return fmt::format("{:.1f} s", seconds);
  const auto s = static_cast<long>(seconds);
  if (s < 3600) return fmt::format("{} min {:02} s", s / 60, s % 60);
  return fmt::format("{} h {:02} min", s / 3600, (s % 3600) / 60);
}

Progress::Progress(std::FILE* out, bool interactive, double log_interval, bool enabled)
    : out_(out), interactive_(interactive), enabled_(enabled), log_interval_(log_interval) {}

bool Progress::is_terminal(std::FILE* out) { return ::isatty(::fileno(out)) == 1; }

void Progress::begin(const std::string& stage) {
  stage_ = stage;
  stage_start_ = last_print_ = Clock::now();
  if (enabled_ && !interactive_) fmt::print(out_, "[{}] started\n", stage_);
}

void Progress::update(double fraction, const std::string& detail) {
  if (!enabled_) return;
  const auto now = Clock::now();
  const double since_print = std::chrono::duration<double>(now - last_print_).count();
  if (since_print < (interactive_ ? 0.2 : log_interval_)) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
  std::string head;
  if (fraction >= 0.0) {
    const double eta = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : NAN;
    head = fmt::format("[{}] {:5.1f} %  elapsed {}  ETA {}", stage_, 100.0 * fraction,
                       format_duration(elapsed), format_duration(eta));
  } else {
    head = fmt::format("[{}] elapsed {}", stage_, format_duration(elapsed));
  }
  if (interactive_)
    fmt::print(out_, "\r\033[K{}  {}", head, detail);
  else
    fmt::print(out_, "{}  {}\n", head, detail);
  std::fflush(out_);
}

void Progress::end(const std::string& detail) {
  if (!enabled_) return;
  const double elapsed = std::chrono::duration<double>(Clock::now() - stage_start_).count();
  fmt::print(out_, "{}[{}] done in {}  {}\n", interactive_ ? "\r\033[K" : "", stage_,
             format_duration(elapsed), detail);
  std::fflush(out_);
}

void Progress::note(const std::string& text) {
  if (!enabled_) return;
  fmt::print(out_, "{}{}\n", interactive_ ? "\r\033[K" : "", text);
  std::fflush(out_);
}

}  // namespace vt
