#include "vibrotriax/sample.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "vibrotriax/integrator.hpp"
#include "vibrotriax/packing.hpp"

namespace vt {

Material material_of(const Config& c) {
  return {c.particles.young, c.particles.tangential_ratio, c.particles.damping_ratio,
          c.cell.wall_young};
}

void apply_config(const Config& c, Simulation& sim) {
  sim.particles.density = c.particles.density;
  sim.material = material_of(c);
  sim.servo = {c.servo.stress_damping, c.servo.memory, c.servo.max_velocity,
               c.servo.count_dashpots};
  sim.dt = c.integrator.dt_fraction * critical_time_step(sim.particles, c.particles.young);
  sim.local_damping = c.integrator.local_damping;
  sim.wall_friction = c.cell.wall_friction;
  double r_min = INFINITY;
  for (const double r : sim.particles.radius) r_min = std::min(r_min, r);
  sim.neighbors = NeighborList(c.integrator.skin * r_min, c.integrator.reorder_every);
}

Simulation build_simulation(const Config& c) {
  std::vector<Sphere> spheres;
  try {
    spheres = c.particles.initial_file.empty()
                  ? random_cloud(c.particles.count, c.particles.radius, c.cell.size,
                                 static_cast<std::uint64_t>(c.random.seed))
                  : read_packing_csv(c.particles.initial_file, c.cell.size);
  } catch (const std::runtime_error& e) {
    throw ConfigError(fmt::format("{}: {}",
                                  c.particles.initial_file.empty() ? "particles.count"
                                                                   : "particles.initial_file",
                                  e.what()));
  }
  Simulation sim;
  sim.particles.resize(spheres.size());
  sim.particles.density = c.particles.density;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    sim.particles.set_sphere(i, spheres[i].position, spheres[i].radius);
    sim.particles.id[i] = static_cast<std::int32_t>(i);
  }
  sim.cell = Cell::cube(c.cell.size, WallMode::Stress);
  apply_config(c, sim);
  return sim;
}

}  // namespace vt
