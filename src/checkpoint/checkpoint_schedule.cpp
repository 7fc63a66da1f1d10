#include "checkpoint/checkpoint_schedule.hpp"

#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace vt {

CheckpointSchedule CheckpointSchedule::parse(const std::string& text) {
  if (text == "never") return {Unit::Never, 0.0};
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  const std::string unit(end);
  auto bad = [&] {
    return std::invalid_argument(fmt::format(
        "--checkpoint-every '{}': expected wall-clock time (600, 600s, 10min, 2h), steps "
        "(20000steps), simulated time (0.05sim) or 'never'",
        text));
  };
  if (end == text.c_str() || !std::isfinite(value) || !(value > 0.0)) throw bad();
  if (unit.empty() || unit == "s") return {Unit::WallSeconds, value};
  if (unit == "min") return {Unit::WallSeconds, 60.0 * value};
  if (unit == "h") return {Unit::WallSeconds, 3600.0 * value};
  if (unit == "steps") {
    if (value != std::floor(value)) throw bad();
    return {Unit::Steps, value};
  }
  if (unit == "sim") return {Unit::SimSeconds, value};
  throw bad();
}

std::string CheckpointSchedule::describe() const {
  switch (unit) {
    case Unit::WallSeconds: return fmt::format("every {} s of wall-clock time", every);
    case Unit::Steps: return fmt::format("every {} steps", every);
    case Unit::SimSeconds: return fmt::format("every {} s of simulated time", every);
    case Unit::Never: return "at stage ends only";
  }
  return "";
}

CheckpointClock::CheckpointClock(const CheckpointSchedule& schedule, std::int64_t step, double dt)
    : schedule_(schedule), dt_(dt), last_step_(step) {}

bool CheckpointClock::due(std::int64_t step, double wall_seconds) const {
  switch (schedule_.unit) {
    case CheckpointSchedule::Unit::WallSeconds: return wall_seconds - last_wall_ >= schedule_.every;
    // Steps and simulated time: on multiples, so a resumed run writes its
    // checkpoints at the same steps as an uninterrupted one.
    case CheckpointSchedule::Unit::Steps:
      return step % static_cast<std::int64_t>(schedule_.every) == 0 && step != last_step_;
    case CheckpointSchedule::Unit::SimSeconds: {
      const auto period = std::max<std::int64_t>(1, std::llround(schedule_.every / dt_));
      return step % period == 0 && step != last_step_;
    }
    case CheckpointSchedule::Unit::Never: return false;
  }
  return false;
}

void CheckpointClock::written(std::int64_t step, double wall_seconds) {
  last_step_ = step;
  last_wall_ = wall_seconds;
}

}  // namespace vt
