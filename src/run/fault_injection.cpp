#include "run/fault_injection.hpp"

#include <algorithm>
#include <limits>

#include <fmt/format.h>

#include "config/config.hpp"

namespace vt {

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
