// Spheres in an otherwise empty cell, for the tests of the contact laws: a
// 1 m fixed cube whose walls are far from every sphere (unless a test moves
// them), the reference material, no friction or damping until a test sets
// them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <numbers>

#include "engine/simulation.hpp"

namespace vt_test {

constexpr double kRadius = 0.01;    // m (docs/model.md section 1)
constexpr double kDensity = 1000;   // kg/m^3
constexpr double kYoung = 1e8;      // Pa

inline double sphere_mass(double r) {
  return kDensity * 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

inline vt::Simulation empty_simulation(std::size_t n, double damping_ratio, double skin) {
  vt::Simulation sim;
  sim.particles.resize(n);
  sim.particles.density = kDensity;
  for (std::size_t i = 0; i < n; ++i) sim.particles.id[i] = static_cast<std::int32_t>(i);
  sim.cell = vt::Cell::cube(1.0, vt::WallMode::Fixed);
  sim.material.young = kYoung;
  sim.material.wall_young = kYoung;
  sim.material.damping_ratio = damping_ratio;
  sim.material.tangential_ratio = 0.3;
  sim.local_damping = 0.0;
  sim.friction = 0.0;
  sim.wall_friction = 0.0;
  sim.neighbors = vt::NeighborList(skin);
  return sim;
}

inline void rebuild(vt::Simulation& sim) {
  sim.neighbors.rebuild(sim.particles, sim.cell, sim.material, sim.pairs, sim.wall_contacts);
}

}  // namespace vt_test
