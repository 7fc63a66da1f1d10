// The energy ledger against closed forms (docs/model.md section 7): a head-on impact, whose
// dashpot takes exactly the kinetic energy the spheres lose, and a sphere
// sliding between two walls, whose sliders take mu F_n times the slip. (Its
// closure on the reference experiment: test_reference_experiment.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/energy_ledger.hpp"
#include "engine/integrator.hpp"
#include "engine/simulation.hpp"
#include "observe/energy_balance.hpp"
#include "observe/macroscopic.hpp"
#include "one_thread.hpp"

namespace {

using vt::Vec3;

constexpr double kRadius = 0.01, kDensity = 1000.0, kYoung = 1e8;

vt::Simulation two_spheres_in_a_fixed_box(double beta_n, double box) {
  vt::Simulation sim;
  sim.particles.resize(2);
  sim.particles.density = kDensity;
  for (std::size_t i = 0; i < 2; ++i) sim.particles.id[i] = static_cast<std::int32_t>(i);
  sim.cell = vt::Cell::cube(box, vt::WallMode::Fixed);
  sim.material = {kYoung, 0.3, beta_n, kYoung};
  sim.neighbors = vt::NeighborList(1e-3);
  return sim;
}

// Two spheres approach head on and part again; returns the kinetic energy
// before and after, and the dashpots' dissipation the ledger counted.
struct Impact {
  double kinetic_before, kinetic_after, viscous, restitution;
};

Impact head_on(double beta_n, double dt_fraction) {
  const vt_test::OneThread one_thread;
  vt::Simulation sim = two_spheres_in_a_fixed_box(beta_n, 1.0);
  const Vec3 n = Vec3(2.0, 1.0, 2.0) / 3.0, centre(0.5, 0.5, 0.5);
  sim.particles.set_sphere(0, centre - (kRadius + 1e-6) * n, kRadius);
  sim.particles.set_sphere(1, centre + (kRadius + 1e-6) * n, kRadius);
  sim.particles.set_velocity(0, 0.05 * n);
  sim.particles.set_velocity(1, -0.05 * n);
  sim.dt = dt_fraction * vt::critical_time_step(sim.particles, kYoung);
  const double before = vt::kinetic_energy(sim.particles);
  const double v_before = (sim.particles.velocity(1) - sim.particles.velocity(0)).dot(n);
  bool touched = false;
  for (int k = 0; k < 1000000; ++k) {
    sim.advance_one_step();
    if (sim.pairs.overlap[0] > 0.0) touched = true;
    // Two steps after opening: the dashpot's work is counted a step late.
    if (touched && sim.pairs.overlap[0] < -1e-7) break;
  }
  sim.advance_one_step();
  EXPECT_TRUE(touched);
  const double v_after = (sim.particles.velocity(1) - sim.particles.velocity(0)).dot(n);
  return {before, vt::kinetic_energy(sim.particles), sim.energy.dissipated_viscous,
          -v_after / v_before};
}

TEST(EnergyLedger, HeadOnImpactDashpotTakesTheKineticEnergyLost) {
  // Resolved time step: the restitution of the closed form, and the
  // dashpot's dissipation is the kinetic energy lost to 1e-4.
  const double beta = 0.3;
  const Impact fine = head_on(beta, 0.01);
  const double e = std::exp(-beta * std::numbers::pi / std::sqrt(1.0 - beta * beta));
  EXPECT_NEAR(fine.restitution, e, 0.01 * e);
  EXPECT_NEAR(fine.kinetic_after, e * e * fine.kinetic_before, 0.02 * fine.kinetic_before);
  const double lost = fine.kinetic_before - fine.kinetic_after;
  EXPECT_NEAR(fine.viscous, lost, 1e-4 * lost);
  // At the run's own time step (0.5 dt_cr, ~9 steps of contact) the ledger
  // closes to the energy error of leapfrog across a contact switching on
  // and off, up to 0.25 (omega dt)^2 = 3 % of the impact's energy
  // (test_energy.cpp): physics of the scheme, not bookkeeping.
  const Impact coarse = head_on(beta, 0.5);
  const double lost_coarse = coarse.kinetic_before - coarse.kinetic_after;
  EXPECT_NEAR(coarse.viscous, lost_coarse, 0.03 * coarse.kinetic_before);
  // Without the kinetic energy the ledger could not close: it is all there is.
  EXPECT_GT(coarse.kinetic_after, 0.05 * coarse.kinetic_before);
  // No dashpot, no dissipation: an elastic impact keeps its energy.
  const Impact elastic = head_on(0.0, 0.01);
  EXPECT_EQ(elastic.viscous, 0.0);
  EXPECT_NEAR(elastic.kinetic_after, elastic.kinetic_before, 1e-4 * elastic.kinetic_before);
}

TEST(EnergyLedger, SphereSlidingBetweenWallsDissipatesMuFnTimesTheSlip) {
  // Squeezed between the z walls with equal overlaps: F_n = k_n u on each,
  // constant (no normal motion, no dashpot work); sliding along x, the two
  // sliders' torques cancel, the sphere does not spin, and it slides until
  // mu F_n has taken its kinetic energy.
  const vt_test::OneThread one_thread;
  const double u = 2e-6, mu = 0.4, v0 = 0.5;
  vt::Simulation sim = two_spheres_in_a_fixed_box(0.3, 0.1);
  sim.particles.resize(1);
  sim.cell.walls[5].position = 2.0 * kRadius - 2.0 * u;  // the high z wall
  sim.particles.set_sphere(0, Vec3(0.05, 0.05, kRadius - u), kRadius);
  sim.particles.set_velocity(0, Vec3(v0, 0.0, 0.0));
  sim.wall_friction = mu;
  // A fine step: the sliders integrate the slip with the velocity of half a
  // step before (as the dashpot does), so the very first step's v0 dt
  // counts in the slip, against the centre's travel; 5e-4 of it here.
  sim.dt = 0.01 * vt::critical_time_step(sim.particles, kYoung);
  const double start_x = sim.particles.x[0];
  const double kinetic0 = vt::kinetic_energy(sim.particles);
  sim.advance_one_step();
  const double elastic1 = vt::elastic_energy(sim);  // the normal springs, and F_t of one step
  for (int k = 0; k < 1000000 && sim.particles.vx[0] > 0.0; ++k) sim.advance_one_step();
  ASSERT_LE(sim.particles.vx[0], 0.0) << "the sphere should have stopped sliding";
  const vt::WallContacts& wc = sim.wall_contacts;
  ASSERT_EQ(wc.size(), 2u);
  const double fn = wc.normal_force[0], kt = wc.tangential_stiffness_now(0);
  EXPECT_NEAR(wc.normal_force[1], fn, 1e-9 * fn);
  EXPECT_NEAR(fn, kYoung * kRadius * u, 1e-6 * fn);
  // Each slider sticks until its spring holds mu F_n (a displacement of
  // mu F_n / k_t), then slips for the rest of the centre's travel.
  const double slip = sim.particles.x[0] - start_x - mu * fn / kt;
  ASSERT_GT(slip, 50.0 * mu * fn / kt);
  EXPECT_NEAR(sim.energy.dissipated_friction, 2.0 * mu * fn * slip, 2e-3 * 2.0 * mu * fn * slip);
  EXPECT_NEAR(std::abs(sim.particles.wy[0]) + std::abs(sim.particles.wz[0]), 0.0, 1e-12);
  // And the balance: no wall moved, no dashpot worked, the kinetic energy
  // went into the sliders and the springs.
  EXPECT_EQ(sim.energy.work_boundary, 0.0);
  EXPECT_NEAR(sim.energy.dissipated_viscous, 0.0, 1e-9 * kinetic0);
  const double balance = kinetic0 - vt::kinetic_energy(sim.particles) -
                         (vt::elastic_energy(sim) - elastic1) - sim.energy.dissipated_friction;
  EXPECT_NEAR(balance, 0.0, 1e-3 * kinetic0);
}

}  // namespace
