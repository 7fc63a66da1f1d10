#include "vibrotriax/simulation.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "vibrotriax/contact_kernel.hpp"
#include "vibrotriax/force_sum.hpp"
#include "vibrotriax/integrator.hpp"

namespace vt {

BlowUp::BlowUp(std::int64_t at_step, std::int64_t id, const std::string& quantity, double value)
    : std::runtime_error(fmt::format("the run blew up at step {}: particle {} has {} = {}",
                                     at_step, id, quantity, value)),
      step(at_step),
      particle_id(id) {}

namespace {

using Clock = std::chrono::steady_clock;

// Adds the time since `since` to `total` and restarts the lap.
inline void lap(double& total, Clock::time_point& since) {
  const auto now = Clock::now();
  total += std::chrono::duration<double>(now - since).count();
  since = now;
}

}  // namespace

void Simulation::blow_up() const {
  const BadParticle bad = find_bad_particle(particles, cell);
  throw BlowUp(step, particles.id[bad.index], bad.quantity, bad.value);
}

void Simulation::advance_one_step() {
  auto t = Clock::now();
  // A position that is not finite stops the run here, before the contact
  // kernel spreads it to the neighbours, so the report names its source.
  const double moved = neighbors.max_displacement(particles);
  if (std::isnan(moved)) blow_up();
  if (neighbors.needs_rebuild(moved, cell))
    neighbors.rebuild(particles, cell, material, pairs, wall_contacts);
  lap(times.neighbor_build, t);
  compute_pair_forces(pairs, particles, friction, dt);
  compute_wall_forces(wall_contacts, particles, cell, wall_friction, dt);
  lap(times.contact_kernel, t);
  sum_forces(particles, pairs, wall_contacts);
  lap(times.force_sum, t);
  const std::size_t escaped = advance(particles, cell, dt, local_damping);
  lap(times.integration, t);
  if (escaped != 0) blow_up();
  // Targets from the faces as they are now, before any wall moves.
  const std::array<double, 3> area{cell.area(0), cell.area(1), cell.area(2)};
  for (int w = 0; w < 6; ++w) {
    const int axis = Cell::axis_of(w);
    if (cell.walls[w].mode == WallMode::Stress)
      servo_step(cell.walls[w], w, target_stress[axis] * area[axis], servo, dt);
  }
  for (int axis = 0; axis < 3; ++axis)
    if (cell.walls[2 * axis].mode == WallMode::StrainRate)
      strain_step(cell, axis, strain_increment[axis], strain_lag, dt);
  lap(times.walls, t);
  ++step;
}

}  // namespace vt
