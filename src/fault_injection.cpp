#include "vibrotriax/fault_injection.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <thread>
#include <limits>

#include <fmt/format.h>

#include "vibrotriax/config.hpp"

namespace vt {

void delay_write_for_tests() {
  static const long delay_ms = [] {
    const char* text = std::getenv("VIBROTRIAX_TEST_WRITE_DELAY_MS");
    return text != nullptr ? std::strtol(text, nullptr, 10) : 0L;
  }();
  if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
}

void FaultInjection::check(const Simulation& sim) const {
  if (nan_step < 0) return;
  const auto& ids = sim.particles.id;
  if (std::find(ids.begin(), ids.end(), nan_particle) == ids.end())
    throw ConfigError(fmt::format("--inject-nan {}:{}: no particle has id {} (the ids are 0 to {})",
                                  nan_step, nan_particle, nan_particle, sim.particles.size() - 1));
  if (nan_step <= sim.step)
    throw ConfigError(fmt::format("--inject-nan {}:{}: step {} is not after the run's start (step {})",
                                  nan_step, nan_particle, nan_step, sim.step));
}

void FaultInjection::apply(Simulation& sim) const {
  if (sim.step != nan_step) return;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    if (sim.particles.id[i] == nan_particle) sim.particles.x[i] = sim.particles.vx[i] = nan;
}

}  // namespace vt
