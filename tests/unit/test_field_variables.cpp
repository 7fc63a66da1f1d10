// The field's variables of a state (observe/field_variables.hpp) against
// states built so that each is known in closed form: spheres carried by the
// cell's affine field plus chosen fluctuations, walls moving at chosen
// rates, and one pair at a chosen overlap.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_setup.hpp"
#include "engine/integrator.hpp"
#include "observe/field_variables.hpp"

namespace {

using vt::Vec3;
using vt_test::kDensity;

// A cube of side 1 m whose walls move so that the strain rates are `rate`
// (each pair symmetric about its centre), with spheres on a 4^3 grid.
vt::Simulation straining_cell(const Vec3& rate) {
  vt::Simulation sim = vt_test::empty_simulation(64, 0.0, 0.1);
  std::size_t i = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c)
        sim.particles.set_sphere(i++, Vec3(0.125 + 0.25 * a, 0.125 + 0.25 * b, 0.125 + 0.25 * c),
                                 vt_test::kRadius);
  for (int axis = 0; axis < 3; ++axis) {
    sim.cell.walls[vt::Cell::low_wall(axis)].velocity = -0.5 * rate[axis];
    sim.cell.walls[vt::Cell::high_wall(axis)].velocity = 0.5 * rate[axis];
  }
  return sim;
}

Vec3 affine(const Vec3& rate, const Vec3& x) {
  return rate.cwiseProduct(x - Vec3(0.5, 0.5, 0.5));
}

}  // namespace

TEST(FieldVariables, TemperatureIsTheFluctuationAboutTheWallsAffineField) {
  const Vec3 rate(0.3, -0.2, 0.05);
  vt::Simulation sim = straining_cell(rate);
  const double pressure = 4e4;
  // Carried exactly by the field: no temperature, however fast it strains.
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    sim.particles.set_velocity(i, affine(rate, sim.particles.position(i)));
  EXPECT_NEAR(vt::measure_field_variables(sim, pressure, pressure).granular_temperature, 0.0,
              1e-18);
  // Fluctuations of speeds 1e-3 and 2e-3 m/s, alternately: <|dv|^2> = 2.5e-6.
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    const double speed = i % 2 == 0 ? 1e-3 : 2e-3;
    const Vec3 direction = Vec3(1.0, i % 3 == 0 ? 1.0 : -2.0, 0.5).normalized();
    sim.particles.set_velocity(i, affine(rate, sim.particles.position(i)) + speed * direction);
  }
  EXPECT_NEAR(vt::measure_field_variables(sim, pressure, pressure).granular_temperature,
              kDensity * 2.5e-6 / pressure, 1e-12 * kDensity * 2.5e-6 / pressure);
}

TEST(FieldVariables, APeriodicCellsVelocitiesAreTheFluctuations) {
  // A periodic cell stores the fluctuations u, so its straining faces add
  // nothing to what the spheres' velocities give.
  vt::Simulation sim = straining_cell(Vec3(0.3, -0.2, 0.05));
  sim.cell.periodic = true;
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    sim.particles.set_velocity(i, Vec3(0.0, i % 2 == 0 ? 3e-3 : -3e-3, 0.0));
  EXPECT_NEAR(vt::measure_field_variables(sim, 1e4, 1e4).granular_temperature,
              kDensity * 9e-6 / 1e4, 1e-12 * kDensity * 9e-6 / 1e4);
}

TEST(FieldVariables, InertialNumberIsTheEquivalentRateOverTheConfinementsTime) {
  // An isochoric triaxial compression at 0.2 1/s: its equivalent rate
  // sqrt(2/3 e':e') is 0.2, the rate shear.inertial_number names. A
  // spherical rate adds nothing (it is not a deformation of shape).
  const double e = 0.2, p = 5e4, d = 2.0 * vt_test::kRadius;
  for (const double spherical : {0.0, 0.07}) {
    vt::Simulation sim = straining_cell(Vec3(0.5 * e + spherical, 0.5 * e + spherical,
                                             -e + spherical));
    const double expected = e * d / std::sqrt(p / kDensity);
    EXPECT_NEAR(vt::measure_field_variables(sim, 4e4, p).inertial_number, expected,
                1e-12 * expected)
        << "spherical rate " << spherical;
  }
}

TEST(FieldVariables, ContactStrainIsTheTouchingPairsMeanOverlapOverTheirDiameter) {
  // Two pairs: one pressed by 4e-5 m (radii 0.01 and 0.015), one apart.
  vt::Simulation sim = vt_test::empty_simulation(4, 0.0, 0.5);
  const double ra = 0.01, rb = 0.015, overlap = 4e-5;
  sim.particles.set_sphere(0, Vec3(0.3, 0.5, 0.5), ra);
  sim.particles.set_sphere(1, Vec3(0.3 + ra + rb - overlap, 0.5, 0.5), rb);
  sim.particles.set_sphere(2, Vec3(0.7, 0.5, 0.5), ra);
  sim.particles.set_sphere(3, Vec3(0.7 + 2.0 * ra + 1e-3, 0.5, 0.5), ra);
  sim.dt = 0.1 * vt::critical_time_step(sim.particles, vt_test::kYoung);
  sim.advance_one_step();  // the kernel measures the overlaps of the state it began with
  ASSERT_GE(sim.pairs.size(), 1u);
  EXPECT_NEAR(vt::measure_field_variables(sim, 4e4, 4e4).contact_strain, overlap / (ra + rb),
              1e-9 * overlap / (ra + rb));
}
