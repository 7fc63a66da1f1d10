// A fault a test asks for (the hidden `--inject-nan STEP:ID`): after step
// STEP, particle ID gets a NaN position and velocity, as if its own update
// had failed, and the next step must detect and report it.
#pragma once

#include <cstdint>

#include "engine/simulation.hpp"

namespace vt {

struct FaultInjection {
  std::int64_t nan_step = -1;  // -1: off
  std::int64_t nan_particle = 0;

  // A fault that is asked for must happen: an unknown particle id or a step
  // already behind the run would silently test nothing (ConfigError).
  void check(const Simulation& sim) const;
  // Applies the fault if `sim` is at its step.
  void apply(Simulation& sim) const;
};

}  // namespace vt
