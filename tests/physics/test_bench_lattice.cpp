// The lattice workload of `vibrotriax bench` (lattice_pack): its walls stand
// where a wall contact carries the same force as a pair contact, so a static
// lattice starts in equilibrium instead of its outer layers relaxing.
#include "setup/lattice_pack.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "config/config.hpp"
#include "engine/force_sum.hpp"
#include "engine/simulation.hpp"

namespace {

using vt::Config;
using vt::Simulation;

TEST(BenchLattice, WallOverlapIsThePairOverlapWhenTheWallsHaveTheParticlesModulus) {
  const Config c;
  ASSERT_EQ(c.cell.wall_young, c.particles.young);
  EXPECT_EQ(vt::lattice_wall_overlap(c), vt::lattice_pair_overlap);
}

TEST(BenchLattice, WallOverlapFollowsTheWallStiffness) {
  // k_n(wall) = 2 E_w r E r / (E_w r + E r) = 4/3 E r for E_w = 2 E, against
  // k_n(pair) = E r: the wall overlap is 3/4 of the pair overlap.
  Config c;
  c.cell.wall_young = 2.0 * c.particles.young;
  EXPECT_NEAR(vt::lattice_wall_overlap(c), 0.75 * vt::lattice_pair_overlap, 1e-20);
}

// One step from rest: the net force each sphere felt (Particles::f*, the sum
// of its contacts at the initial positions) against the force of one contact.
void expect_equilibrium(const Config& c, int side) {
  Simulation sim = vt::lattice_pack(side, c);
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    sim.particles.set_velocity(i, vt::Vec3(0.0, 0.0, 0.0));
  sim.advance_one_step();

  const auto n = static_cast<std::int64_t>(side);
  std::int64_t pairs = 0, walls = 0;
  double pair_force = 0.0;
  for (std::size_t s = 0; s < sim.pairs.size(); ++s)
    if (sim.pairs.overlap[s] > 0.0) {
      ++pairs;
      pair_force = std::max(pair_force, sim.pairs.normal_force_magnitude(s));
    }
  ASSERT_EQ(pairs, 3 * n * n * (n - 1));
  ASSERT_GT(pair_force, 0.0);
  for (std::size_t s = 0; s < sim.wall_contacts.size(); ++s)
    if (sim.wall_contacts.overlap[s] > 0.0) {
      ++walls;
      EXPECT_NEAR(sim.wall_contacts.normal_force[s], pair_force, 1e-9 * pair_force);
    }
  EXPECT_EQ(walls, 6 * n * n);

  double worst = 0.0;
  const vt::ParticleForces f = vt::sum_forces(sim.particles, sim.pairs, sim.wall_contacts);
  for (std::size_t i = 0; i < f.size(); ++i) worst = std::max(worst, f.force(i).norm());
  // Rounding of the positions only (1e-17 m x 1e6 N/m); with the walls at
  // half the pair overlap, the outer spheres felt half a contact force.
  EXPECT_LT(worst, 1e-9 * pair_force) << "net force " << worst << " N against " << pair_force
                                      << " N per contact";
}

TEST(BenchLattice, StartsInEquilibrium) { expect_equilibrium(Config{}, 5); }

TEST(BenchLattice, StartsInEquilibriumWithStifferWalls) {
  Config c;
  c.cell.wall_young = 3.0 * c.particles.young;
  expect_equilibrium(c, 4);
}

// Hertz-Mindlin's K differ between a pair and a wall contact (R* = r/2
// against r, so K_pair = K_wall / sqrt 2), and the wall overlap is smaller
// than the pair's: the forces balance all the same.
TEST(BenchLattice, StartsInEquilibriumWithHertzMindlin) {
  Config c;
  c.particles.contact_law = vt::ContactLaw::hertz_mindlin;
  expect_equilibrium(c, 5);
  EXPECT_LT(vt::lattice_wall_overlap(c), vt::lattice_pair_overlap);
}

}  // namespace
