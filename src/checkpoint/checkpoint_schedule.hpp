// When to write periodic checkpoints: `--checkpoint-every` takes
//   600, 600s, 10min, 2h   wall-clock time (a bare number is seconds)
//   20000steps             time steps
//   0.05sim                simulated seconds
//   never                  only at the end of each stage
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace vt {

struct CheckpointSchedule {
  enum class Unit { WallSeconds, Steps, SimSeconds, Never };
  Unit unit = Unit::WallSeconds;
  double every = 600.0;

  // Throws std::invalid_argument with the accepted forms in the message.
  static CheckpointSchedule parse(const std::string& text);
  std::string describe() const;
};

// Decides, step by step, whether a periodic checkpoint is due.
class CheckpointClock {
 public:
  CheckpointClock(const CheckpointSchedule& schedule, std::int64_t step, double dt);
  bool due(std::int64_t step, double wall_seconds) const;
  void written(std::int64_t step, double wall_seconds);

 private:
  CheckpointSchedule schedule_;
  double dt_;
  std::int64_t last_step_;
  double last_wall_ = 0.0;
};

}  // namespace vt
