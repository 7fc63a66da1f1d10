// The periodic cell (docs/model.md section 8) against closed forms and
// invariants: the Love-Weber stress of a compressed simple-cubic lattice, a
// lattice carried exactly affinely by an imposed L with every contact (across
// a face or not) at the force of its stretched spacing, a collision across a
// face equal to the same collision inside the box, the fluctuations'
// momentum, and the protocol on the periodic cell: the lateral axes at P
// through a 125 Hz vibration, the ledger closed, the same bits on any
// thread count, the vibration along x and by stress.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <omp.h>

#include "bits.hpp"
#include "config/config.hpp"
#include "contact_setup.hpp"
#include "engine/contact_kernel.hpp"
#include "engine/integrator.hpp"
#include "observe/dynamic_response.hpp"
#include "observe/energy_balance.hpp"
#include "observe/macroscopic.hpp"
#include "one_thread.hpp"
#include "protocol/protocol.hpp"
#include "setup/specimen.hpp"
#include "vibration_series.hpp"

namespace {

using vt_test::kRadius;

// An n^3 simple-cubic lattice of spacing `spacing` filling a periodic cube
// (so every sphere has six neighbours, some across faces), at rest.
vt::Simulation periodic_lattice(int n, double spacing, double damping_ratio) {
  const auto count = static_cast<std::size_t>(n * n * n);
  vt::Simulation sim = vt_test::empty_simulation(count, damping_ratio, 0.1 * kRadius);
  sim.cell = vt::Cell::cube(n * spacing, vt::WallMode::Fixed);
  sim.cell.periodic = true;
  std::size_t i = 0;
  for (int ix = 0; ix < n; ++ix)
    for (int iy = 0; iy < n; ++iy)
      for (int iz = 0; iz < n; ++iz)
        sim.particles.set_sphere(i++, {(ix + 0.5) * spacing, (iy + 0.5) * spacing, (iz + 0.5) * spacing},
                                 kRadius);
  sim.dt = 0.2 * vt::critical_time_step(sim.particles, vt_test::kYoung);
  return sim;
}

std::size_t touching(const vt::PairContacts& pc) {
  std::size_t n = 0;
  for (const double u : pc.overlap) n += u > 0.0;
  return n;
}

// The config of the small experiment (configs/small.toml) in a periodic cell.
vt::Config small_periodic() {
  vt::Config c = vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/small.toml");
  c.cell.boundary = vt::Boundary::periodic;
  return c;
}

}  // namespace

// sigma_kk = (1/V) sum f_k d_k: n^3 contacts per axis of force k_n u at
// branch s in a volume (n s)^3, so k_n u / s^2 on every axis, the kinetic
// part zero.
TEST(PeriodicCell, LoveWeberStressOfACompressedSimpleCubicLatticeIsKnUOverSSquared) {
  const vt_test::OneThread one_thread;
  const int n = 4;
  const double u = 2e-5, spacing = 2.0 * kRadius - u;
  vt::Simulation sim = periodic_lattice(n, spacing, 0.3);
  sim.advance_one_step();
  ASSERT_EQ(touching(sim.pairs), static_cast<std::size_t>(3 * n * n * n));
  const double kn = sim.pairs.normal_stiffness(0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(sim.cell.stress(k), kn * u / (spacing * spacing), 1e-9 * kn * u / (spacing * spacing))
        << "axis " << k;
    EXPECT_LT(sim.cell.kinetic_stress[static_cast<std::size_t>(k)], 1e-20 * kn * u);
  }
}

// Under an imposed L (here compressing x, stretching y, holding z) the
// lattice follows the box exactly: every centre stays at the affine image
// of where it began, no sphere gains a fluctuating velocity, and every
// contact, inside or across a face, carries the force of its axis's
// stretched spacing (spring and dashpot) to rounding.
TEST(PeriodicCell, AnImposedVelocityGradientCarriesALatticeAffinely) {
  const vt_test::OneThread one_thread;
  const int n = 3;
  const double spacing = 2.0 * kRadius - 1e-4;
  vt::Simulation sim = periodic_lattice(n, spacing, 0.3);
  for (const int axis : {0, 1})
    for (const std::size_t w : {vt::Cell::low_wall(axis), vt::Cell::high_wall(axis)})
      sim.cell.walls[w].mode = vt::WallMode::StrainRate;
  sim.strain_increment = {2e-7, -1e-7, 0.0};  // compression positive, per step
  const vt::Simulation start = sim;
  const int steps = 400;
  std::array<double, 3> spacing_before{spacing, spacing, spacing};
  for (int s = 0; s < steps; ++s) {
    for (int k = 0; k < 3; ++k)
      spacing_before[static_cast<std::size_t>(k)] = spacing * sim.cell.length(k) / start.cell.length(k);
    sim.advance_one_step();
  }
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double stretch = sim.cell.length(k) / start.cell.length(k);
      const double centre = start.cell.centre(k);
      const double expected = centre + stretch * (start.particles.position(i)[k] - centre);
      // Wrapped into the box by whole box lengths at a rebuild, or not.
      double x = sim.particles.position(i)[k];
      x -= sim.cell.length(k) * std::round((x - expected) / sim.cell.length(k));
      EXPECT_NEAR(x, expected, 1e-13) << "particle " << i << " axis " << k;
      EXPECT_LT(std::abs(sim.particles.velocity(i)[k]), 1e-12) << "particle " << i;
    }
  // The x spacing has shrunk by exp(-400 2e-7) and y grown by exp(400 1e-7).
  EXPECT_NEAR(sim.cell.length(0) / start.cell.length(0), std::exp(-steps * 2e-7), 1e-14);
  EXPECT_NEAR(sim.cell.length(1) / start.cell.length(1), std::exp(steps * 1e-7), 1e-14);
  const double kn = sim.pairs.normal_stiffness(0), cn = sim.pairs.normal_damping(0);
  std::size_t across = 0, checked = 0;
  for (std::size_t c = 0; c < sim.pairs.size(); ++c) {
    if (!(sim.pairs.overlap[c] > 0.0)) continue;
    const double fx = sim.pairs.fx[c], fy = sim.pairs.fy[c], fz = sim.pairs.fz[c];
    const int k = std::abs(fx) > std::abs(fy) ? (std::abs(fx) > std::abs(fz) ? 0 : 2)
                                              : (std::abs(fy) > std::abs(fz) ? 1 : 2);
    const auto axis = static_cast<std::size_t>(k);
    // The force of the last step, at the spacing before the last move.
    const double s = spacing_before[axis];
    const double s_prior = spacing * (k == 0 ? std::exp(-(steps - 2) * 2e-7)
                                             : k == 1 ? std::exp((steps - 2) * 1e-7) : 1.0);
    const double closing = (s - s_prior) / sim.dt;  // v_n, positive when separating
    const double expected = kn * (2.0 * kRadius - s) - cn * closing;
    EXPECT_NEAR(std::abs(std::array{fx, fy, fz}[axis]), expected, 1e-9 * expected) << "slot " << c;
    across += sim.pairs.sx[c] != 0.0f || sim.pairs.sy[c] != 0.0f || sim.pairs.sz[c] != 0.0f;
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<std::size_t>(3 * n * n * n));
  EXPECT_GE(across, static_cast<std::size_t>(3 * n * n));
}

// Two spheres colliding obliquely, spinning, with friction and damping:
// the same collision straddling the x and y faces (each sphere meeting the
// other's image) gives the same relative motion as inside the box.
TEST(PeriodicCell, ACollisionAcrossAFaceIsTheSameCollisionInside) {
  const vt_test::OneThread one_thread;
  auto collide = [](const vt::Vec3& where) {
    vt::Simulation sim = vt_test::empty_simulation(2, 0.3, 0.1 * kRadius);
    sim.cell = vt::Cell::cube(0.1, vt::WallMode::Fixed);
    sim.cell.periodic = true;
    sim.friction = 0.3;
    sim.particles.set_sphere(0, where, kRadius);
    sim.particles.set_sphere(1, where + vt::Vec3(0.0199, 0.004, 0.0), kRadius);
    sim.particles.set_velocity(0, {0.05, 0.01, -0.02});
    sim.particles.set_velocity(1, {-0.05, 0.0, 0.01});
    sim.particles.set_spin(0, {1.0, -2.0, 0.5});
    sim.dt = 0.2 * vt::critical_time_step(sim.particles, vt_test::kYoung);
    for (int s = 0; s < 600; ++s) sim.advance_one_step();
    return sim;
  };
  const vt::Simulation inside = collide({0.04, 0.05, 0.05});
  // Sphere 0 near the high x face, sphere 1 beyond it (wrapped at the first
  // build): their contact is across the face, and across y too.
  const vt::Simulation across = collide({0.09, 0.098, 0.05});
  ASSERT_GT(across.neighbors.builds(), 0);
  const auto relative = [](const vt::Simulation& sim, const vt::Vec3& box) {
    vt::Vec3 d = sim.particles.position(1) - sim.particles.position(0);
    for (int k = 0; k < 3; ++k) d[k] -= box[k] * std::round(d[k] / box[k]);
    return d;
  };
  const vt::Vec3 box(0.1, 0.1, 0.1);
  EXPECT_LT((relative(across, box) - relative(inside, box)).norm(), 1e-14);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_LT((across.particles.velocity(i) - inside.particles.velocity(i)).norm(), 1e-11);
    EXPECT_LT((across.particles.spin(i) - inside.particles.spin(i)).norm(), 1e-9);
  }
  // They did collide: the spin of sphere 1 came from friction.
  EXPECT_GT(inside.particles.spin(1).norm(), 1e-3);
  EXPECT_GT(inside.energy.dissipated_friction, 0.0);
}

// Contact forces are equal and opposite and the affine field is not in the
// stored velocities: without local damping (which acts per sphere) the
// fluctuations' total momentum stays zero through a compaction.
TEST(PeriodicCell, TheFluctuationsTotalMomentumStaysZero) {
  const vt_test::OneThread one_thread;
  vt::Config config = small_periodic();
  config.integrator.local_damping = 0.0;
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  double largest = 0.0, worst = 0.0;
  for (int s = 0; s < 6000; ++s) {
    protocol.advance();
    vt::Vec3 momentum = vt::Vec3::Zero();
    double scale = 0.0;
    for (std::size_t i = 0; i < sim.particles.size(); ++i) {
      momentum += sim.particles.mass(i) * sim.particles.velocity(i);
      scale += sim.particles.mass(i) * sim.particles.velocity(i).norm();
    }
    largest = std::max(largest, scale);
    if (scale > 0.0) worst = std::max(worst, momentum.norm() / scale);
  }
  EXPECT_GT(touching(sim.pairs), 100u);
  EXPECT_GT(largest, 0.0);
  EXPECT_LT(worst, 1e-12);
}

// The small experiment on the periodic cell: the stress axes hold P, on
// average within the walls' 1 % and at every step of the 125 Hz vibration
// within 5 %; the ledger closes below 1 % in every stage.
TEST(PeriodicCell, TheLateralAxesHoldPThroughTheVibrationAndTheLedgerCloses) {
  const vt_test::OneThread one_thread;
  const vt::Config config = small_periodic();
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  const double p = config.compaction.pressure;
  double sum = 0.0, worst = 0.0;
  std::size_t steps = 0;
  vt::EnergyLedger at_start = sim.energy;
  double energy_at_start = 0.0;
  auto stored = [&] { return vt::kinetic_energy(sim.particles) + vt::elastic_energy(sim); };
  vt::Stage stage = vt::Stage::Compaction;
  std::vector<double> closures;
  auto close_stage = [&] {
    const vt::EnergyLedger& e = sim.energy;
    const double work = e.work_boundary - at_start.work_boundary;
    const double lost = (e.dissipated_viscous - at_start.dissipated_viscous) +
                        (e.dissipated_friction - at_start.dissipated_friction) +
                        (e.dissipated_damping - at_start.dissipated_damping);
    closures.push_back((work - (stored() - energy_at_start) - lost) / work);
    at_start = e;
    energy_at_start = stored();
  };
  while (!protocol.finished()) {
    protocol.advance();
    if (protocol.state.stage != stage) {
      close_stage();
      stage = protocol.state.stage;
    }
    if (stage != vt::Stage::Vibration) continue;
    for (int k = 0; k < 2; ++k) {
      sum += sim.cell.stress(k);
      worst = std::max(worst, std::abs(sim.cell.stress(k) - p) / p);
    }
    ++steps;
  }
  close_stage();
  ASSERT_GT(steps, 2000u);
  EXPECT_NEAR(sum / (2.0 * static_cast<double>(steps)), p, 0.01 * p);
  EXPECT_LT(worst, 0.05);
  ASSERT_EQ(closures.size(), 3u);
  for (const double c : closures) EXPECT_LT(std::abs(c), 0.01);
  // The vibration moved the z faces at 125 Hz: L_zz changed sign.
  EXPECT_EQ(sim.cell.walls[4].mode, vt::WallMode::StrainRate);
}

// The same bits with 1 to 4 threads through a rebuild of the images.
TEST(PeriodicCell, TheStateIsBitwiseTheSameOnAnyThreadCount) {
  const vt::Config config = small_periodic();
  vt::Simulation start = vt::build_simulation(config);
  {
    const vt_test::OneThread one_thread;
    vt::Protocol protocol(config, start);
    for (int s = 0; s < 3000; ++s) protocol.advance();  // in the compaction's thick
  }
  const vt::Simulation shared = start;
  auto run = [&](int threads) {
    const int saved = omp_get_max_threads();
    omp_set_num_threads(threads);
    vt::Simulation sim = shared;
    for (int s = 0; s < 1500; ++s) sim.advance_one_step();
    omp_set_num_threads(saved);
    return sim;
  };
  const vt::Simulation one = run(1);
  EXPECT_GT(one.neighbors.builds(), shared.neighbors.builds());
  for (const int threads : {2, 3, 4}) {
    const vt::Simulation other = run(threads);
    EXPECT_TRUE(vt_test::same_bits(one.particles.x, other.particles.x)) << threads;
    EXPECT_TRUE(vt_test::same_bits(one.particles.vz, other.particles.vz)) << threads;
    EXPECT_TRUE(vt_test::same_bits(one.pairs.sx, other.pairs.sx)) << threads;
    for (int w = 0; w < 6; ++w) EXPECT_EQ(one.cell.wall(w).position, other.cell.wall(w).position);
    EXPECT_EQ(one.cell.velocity_gradient, other.cell.velocity_gradient);
    EXPECT_EQ(one.energy.work_boundary, other.energy.work_boundary);
  }
}

// The vibration's other modes on the periodic cell: along x the x faces
// follow the imposed strain exactly while z holds its point-A length and y
// keeps P; cycled by stress, sigma_z swings by the asked amplitude.
TEST(PeriodicCell, VibrationAlongXAndByStressDriveTheFacesAsTheyDriveWalls) {
  const vt_test::OneThread one_thread;
  {
    vt::Config config = small_periodic();
    config.vibration.axis = vt::Axis::x;
    vt::Simulation sim = vt::build_simulation(config);
    vt::Protocol protocol(config, sim);
    double z_at_a = 0.0, x_at_a = 0.0, y_sum = 0.0, worst_law = 0.0;
    std::size_t steps = 0;
    const double omega = 2.0 * std::numbers::pi * config.vibration.frequency;
    const double a_d = config.vibration.amplitude / omega;
    while (!protocol.finished()) {
      protocol.advance();
      if (protocol.state.stage == vt::Stage::Shear && protocol.state.next_stage_pending) {
        z_at_a = sim.cell.length(2);
        x_at_a = sim.cell.length(0);
      }
      if (protocol.state.stage != vt::Stage::Vibration) continue;
      ASSERT_EQ(sim.cell.length(2), z_at_a) << "the z faces moved";
      // eps_dot = A_v sin(omega t) compression positive: ln(l / l_A) =
      // -A_d (1 - cos omega t).
      const double t = protocol.stage_time();
      worst_law = std::max(worst_law, std::abs(std::log(sim.cell.length(0) / x_at_a) +
                                               a_d * (1.0 - std::cos(omega * t))));
      y_sum += sim.cell.stress(1);
      ++steps;
    }
    ASSERT_GT(steps, 1000u);
    EXPECT_LT(worst_law, 1e-12);
    EXPECT_NEAR(y_sum / static_cast<double>(steps), config.compaction.pressure,
                0.01 * config.compaction.pressure);
  }
  {
    vt::Config config = small_periodic();
    config.vibration.mode = vt::VibrationMode::axial_stress;
    config.vibration.stress_amplitude = 1e4;
    vt::Simulation sim = vt::build_simulation(config);
    vt::Protocol protocol(config, sim);
    const vt_test::StressSeries z = vt_test::vibration_sigma_z(protocol, sim);
    const double omega = 2.0 * std::numbers::pi * config.vibration.frequency;
    EXPECT_NEAR(vt::first_harmonic(z.t, z.sigma_z, omega).amplitude, 1e4, 0.05 * 1e4);
  }
}
