// Rolling resistance (docs/model.md section 2.3): a spinning sphere held
// between two walls slows at the model's rate, 2 mu_r R F_n / I once its
// springs reach their cap, and stops, the ledger's rolling term taking the
// kinetic energy it loses; its dashpot settles it; two spheres exchange
// equal and opposite torques, so their angular momentum is kept.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Geometry>

#include "contact_setup.hpp"
#include "engine/contact_kernel.hpp"
#include "engine/integrator.hpp"
#include "engine/simulation.hpp"
#include "observe/energy_balance.hpp"
#include "observe/macroscopic.hpp"
#include "one_thread.hpp"

namespace {

using vt::Vec3;
using vt_test::kRadius;
using vt_test::kYoung;

constexpr double kOverlap = 1e-5;  // m, at each wall
constexpr double kRollingFriction = 0.1;

// One reference sphere at the centre, pressed by the z walls (each at
// kOverlap), spinning about y; no sliding friction, so only the rolling
// resistance acts on its spin.
vt::Simulation pinched_spinning_sphere(double spin, double rolling_damping) {
  vt::Simulation sim = vt_test::empty_simulation(1, 0.0, 1e-3);
  sim.material.rolling_friction = kRollingFriction;
  sim.material.rolling_damping = rolling_damping;
  sim.particles.set_sphere(0, {0.5, 0.5, 0.5}, kRadius);
  sim.particles.set_spin(0, {0.0, spin, 0.0});
  sim.cell.wall(4).position = 0.5 - kRadius + kOverlap;
  sim.cell.wall(5).position = 0.5 + kRadius - kOverlap;
  sim.dt = 0.02 * vt::critical_time_step(sim.particles, kYoung);
  return sim;
}

TEST(RollingResistance, ASpinningSphereSlowsAtTheCappedTorqueAndStops) {
  const vt_test::OneThread one_thread;
  // Fast enough that the springs wind up to their cap (M_max / k_r, 3e-4 rad)
  // long before the spin stops (after 0.17 rad).
  const double spin = 200.0;  // rad/s
  vt::Simulation sim = pinched_spinning_sphere(spin, 0.0);
  const double inertia = sim.particles.inertia(0);
  // Each wall: F_n = k_n u with k_n = E r (equal moduli in series), R* = r.
  const double fn = kYoung * kRadius * kOverlap;
  const double deceleration = 2.0 * kRollingFriction * kRadius * fn / inertia;
  const double kinetic_0 = 0.5 * inertia * spin * spin;
  // The walls' normal springs hold energy from the start: E_0 counts it.
  vt::Simulation start = sim;
  vt_test::rebuild(start);
  vt::compute_wall_forces(start.wall_contacts, start.particles, start.cell, 0.0, start.dt);
  const double energy_0 = kinetic_0 + vt::elastic_energy(start);
  double previous = spin, t_stop = -1.0, max_closure = 0.0;
  std::vector<double> rates;
  for (int k = 0; k < 2'000'000 && t_stop < 0.0; ++k) {
    sim.advance_one_step();
    const double w = sim.particles.wy[0];
    if (w < 0.8 * spin && w > 0.2 * spin) rates.push_back((previous - w) / sim.dt);
    if (w <= 0.0 && previous > 0.0) t_stop = (k + previous / (previous - w)) * sim.dt;
    previous = w;
    const double stored = vt::elastic_energy(sim), kinetic = vt::kinetic_energy(sim.particles);
    max_closure = std::max(max_closure, std::abs(energy_0 - kinetic - stored -
                                                 sim.energy.dissipated_rolling) / kinetic_0);
  }
  ASSERT_FALSE(rates.empty());
  for (const double rate : rates) ASSERT_NEAR(rate / deceleration, 1.0, 1e-6);
  // The springs wind up to the cap first, over M_max / (k_r w): a few steps.
  const double t_expected = spin / deceleration;
  std::printf("[ measured ] pinched sphere: stops at t = %.6g s (closed form %.6g s), "
              "ledger closes to %.2g of E_kin\n",
              t_stop, t_expected, max_closure);
  EXPECT_NEAR(t_stop / t_expected, 1.0, 1e-3);
  // Energy: what the spin lost went into the rolling term (and its springs),
  // but for leapfrog's offset between the half-step spin's kinetic energy and
  // the springs' at the step, of order w_r dt (the springs' frequency) of
  // their energy: bounded by the two springs' energy at the cap, M_max^2 /
  // k_r (1e-3 of E_kin here; 5e-4 measured, 2e-3 at five times the step).
  const double k_r = sim.material.tangential_ratio * kYoung * kRadius * kRadius * kRadius;
  const double m_max = kRollingFriction * kRadius * fn;
  EXPECT_LT(max_closure, m_max * m_max / k_r / kinetic_0);
  EXPECT_GT(sim.energy.dissipated_rolling, 0.99 * kinetic_0);
  EXPECT_EQ(sim.energy.dissipated_friction, 0.0);
}

TEST(RollingResistance, ItsDashpotSettlesTheSpringsAndTheLedgerStillCloses) {
  const vt_test::OneThread one_thread;
  const double spin = 200.0;
  vt::Simulation sim = pinched_spinning_sphere(spin, 0.5);
  const double kinetic_0 = 0.5 * sim.particles.inertia(0) * spin * spin;
  vt::Simulation start = sim;
  vt_test::rebuild(start);
  vt::compute_wall_forces(start.wall_contacts, start.particles, start.cell, 0.0, start.dt);
  const double normal_springs = vt::elastic_energy(start);
  for (int k = 0; k < 100'000; ++k) sim.advance_one_step();
  EXPECT_LT(std::abs(sim.particles.wy[0]), 1e-6 * spin);
  const double stored = vt::elastic_energy(sim) - normal_springs;
  EXPECT_LT(stored, 1e-6 * kinetic_0) << "the rolling springs still hold energy";
  const double kinetic = vt::kinetic_energy(sim.particles);
  // The dashpot's power is taken at the half-step spin, not centred on the
  // step as the normal dashpot's is (energy_ledger.hpp): an O(dt) bias, 1e-4
  // here; the ledger's bound is 1 %.
  EXPECT_NEAR((kinetic + stored + sim.energy.dissipated_rolling) / kinetic_0, 1.0, 1e-3);
}

TEST(RollingResistance, TwoSpheresExchangeOppositeTorquesAndKeepTheirAngularMomentum) {
  const vt_test::OneThread one_thread;
  vt::Simulation sim = vt_test::empty_simulation(2, 0.3, 1e-3);
  sim.material.rolling_friction = kRollingFriction;
  sim.material.rolling_damping = 0.2;
  const double u = 1e-5;
  sim.particles.set_sphere(0, {0.5, 0.5, 0.5 - kRadius + 0.5 * u}, kRadius);
  sim.particles.set_sphere(1, {0.5, 0.5, 0.5 + kRadius - 0.5 * u}, kRadius);
  sim.particles.set_spin(0, {3.0, -1.0, 0.5});
  sim.particles.set_spin(1, {-1.0, 2.0, 0.0});
  sim.dt = 0.1 * vt::critical_time_step(sim.particles, kYoung);
  const auto angular_momentum = [&] {
    const auto& p = sim.particles;
    Vec3 total = Vec3::Zero();
    for (std::size_t i = 0; i < 2; ++i)
      total += p.inertia(i) * p.spin(i) + p.mass(i) * p.position(i).cross(p.velocity(i));
    return total;
  };
  const Vec3 before = angular_momentum();
  for (int k = 0; k < 2000; ++k) sim.advance_one_step();
  ASSERT_FALSE(sim.pairs.mrx.empty());
  // Both spins changed: the couple acted.
  EXPECT_GT((sim.particles.spin(0) - Vec3(3.0, -1.0, 0.5)).norm(), 0.1);
  EXPECT_LT((angular_momentum() - before).norm(), 1e-12 * before.norm() + 1e-18);
}

}  // namespace
