#include "setup/lattice_pack.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "engine/contact_law.hpp"
#include "setup/specimen.hpp"

namespace vt {

int lattice_side_for(std::int64_t particles) {
  if (particles < 1) throw std::invalid_argument("a lattice needs at least one particle");
  const int below = static_cast<int>(std::cbrt(static_cast<double>(particles)));
  auto distance = [&](std::int64_t n) { return std::llabs(n * n * n - particles); };
  int best = std::max(1, below - 1);
  for (int n = best + 1; n <= below + 1; ++n)
    if (distance(n) < distance(best)) best = n;
  if (best > 1024) throw std::invalid_argument(fmt::format("{} particles is too many", particles));
  return best;
}

double lattice_wall_overlap(const Config& c) {
  const Material material = material_of(c);
  const double r = c.particles.radius;
  // The mass only enters the damping, not k_n.
  const double pair_kn = pair_constants(r, r, 1.0, 1.0, material).normal_stiffness;
  const double wall_kn = wall_constants(r, 1.0, material).normal_stiffness;
  // A static outer sphere: k_n(wall) u_wall = k_n(pair) u_pair along the
  // axis; with E_wall = E, both k_n are E r and u_wall = u_pair exactly.
  // Hertz-Mindlin's K u^(3/2) the same with the ratio to the power 2/3.
  const double ratio = pair_kn / wall_kn;
  return lattice_pair_overlap * (material.hertz_mindlin ? std::cbrt(ratio * ratio) : ratio);
}

Simulation lattice_pack(int per_side, const Config& c) {
  if (per_side < 1 || per_side > 1024)
    throw std::invalid_argument(fmt::format("lattice side {} is not in [1, 1024]", per_side));
  const double r = c.particles.radius;
  const double spacing = 2.0 * r - lattice_pair_overlap;
  // Outer centres from the low walls; the high walls the same distance past
  // the last centres, so every wall contact carries the pair force. In a
  // periodic cell, half a spacing from each face: the outer spheres touch
  // the other side's images at the pair overlap.
  const bool periodic = c.cell.boundary == Boundary::periodic;
  const double first = periodic ? 0.5 * spacing : r - lattice_wall_overlap(c);
  const std::size_t n = static_cast<std::size_t>(per_side);

  Simulation sim;
  sim.particles.resize(n * n * n);
  sim.particles.density = c.particles.density;
  // Same uniform mapping as the random cloud: the velocities do not depend on
  // the standard library's distributions.
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.random.seed));
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  auto velocity = [&] { return lattice_velocity * (2.0 * uniform() - 1.0); };
  std::size_t i = 0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t l = 0; l < n; ++l, ++i) {
        const Vec3 position(first + static_cast<double>(l) * spacing,
                            first + static_cast<double>(j) * spacing,
                            first + static_cast<double>(k) * spacing);
        sim.particles.set_sphere(i, position, r);
        sim.particles.id[i] = static_cast<std::int32_t>(i);
        // Drawn in a fixed order: as the arguments of one call they would not be.
        const double vx = velocity(), vy = velocity(), vz = velocity();
        sim.particles.set_velocity(i, Vec3(vx, vy, vz));
      }

  sim.cell = Cell::cube(periodic ? static_cast<double>(n) * spacing
                                 : 2.0 * first + static_cast<double>(n - 1) * spacing,
                        WallMode::Fixed);
  apply_config(c, sim);
  // The law of the shear and the vibration, which the benchmarks time.
  sim.friction = c.particles.friction;
  return sim;
}

}  // namespace vt
