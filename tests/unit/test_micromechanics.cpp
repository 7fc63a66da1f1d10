// The contact network and the dynamic response against what is known by
// construction (docs/model.md section 7): fabrics of hand-made and of isotropic random
// normals, a network with known rattlers, and the first harmonic of
// synthetic series with a known amplitude and lag.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "engine/contact_kernel.hpp"
#include "engine/simulation.hpp"
#include "observe/dynamic_response.hpp"
#include "observe/micromechanics.hpp"

namespace {

using vt::Vec3;

// The fabric sums of a list of unit normals, each of weight 1.
vt::Fabric fabric_of_normals(const std::vector<Vec3>& normals) {
  vt::SymmetricTensor sum{};
  for (const Vec3& n : normals) {
    const Vec3 u = n.normalized();
    const double outer[6] = {u.x() * u.x(), u.y() * u.y(), u.z() * u.z(),
                             u.x() * u.y(), u.y() * u.z(), u.z() * u.x()};
    for (std::size_t k = 0; k < 6; ++k) sum[k] += outer[k];
  }
  return vt::fabric_of(sum, static_cast<double>(normals.size()));
}

TEST(Fabric, HandMadeNetworksHaveTheirKnownAnisotropy) {
  // All along z: F = diag(0, 0, 1), a_ij = (15/2) diag(-1/3, -1/3, 2/3), a = 5.
  const vt::Fabric axial = fabric_of_normals({Vec3(0, 0, 1), Vec3(0, 0, -1)});
  EXPECT_NEAR(axial.anisotropy, 5.0, 1e-12);
  EXPECT_NEAR(axial.zz, 1.0, 1e-15);
  // The three axes equally: isotropic, a = 0 exactly.
  const vt::Fabric cubic = fabric_of_normals({Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)});
  EXPECT_NEAR(cubic.anisotropy, 0.0, 1e-14);
  EXPECT_NEAR(cubic.zz, 1.0 / 3.0, 1e-15);
  // Two thirds along z, a sixth along x and along y: F = diag(1/6, 1/6, 2/3),
  // a_ij = (15/2) diag(-1/6, -1/6, 1/3), a = sqrt(2/3 * 9.375) = 2.5, and in
  // size a_zz = (15/2)(F_zz - 1/3) for a network symmetric about z.
  const vt::Fabric oblate = fabric_of_normals(
      {Vec3(0, 0, 1), Vec3(0, 0, 1), Vec3(0, 0, 1), Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)});
  EXPECT_NEAR(oblate.anisotropy, 2.5, 1e-12);
  EXPECT_NEAR(oblate.anisotropy, 7.5 * (oblate.zz - 1.0 / 3.0), 1e-12);
  // An off-diagonal fabric: all normals at 45 degrees in the x-z plane, as
  // uniaxial as the first, a = 5 again though F_zz = 1/2.
  const vt::Fabric tilted = fabric_of_normals({Vec3(1, 0, 1), Vec3(-1, 0, -1)});
  EXPECT_NEAR(tilted.anisotropy, 5.0, 1e-12);
  EXPECT_NEAR(tilted.zz, 0.5, 1e-15);
}

TEST(Fabric, IsotropicRandomNormalsGiveZeroWithinTheSamplingError) {
  // For N normals uniform on the sphere, E[a^2] = 25 / N: a_rms = 5 / sqrt(N).
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  for (const std::size_t n : {1000u, 10000u, 100000u}) {
    std::vector<Vec3> normals;
    for (std::size_t k = 0; k < n; ++k) normals.emplace_back(normal(rng), normal(rng), normal(rng));
    const double a = fabric_of_normals(normals).anisotropy;
    const double rms = 5.0 / std::sqrt(static_cast<double>(n));
    EXPECT_LT(a, 3.0 * rms) << n << " normals";
    EXPECT_GT(a, 0.1 * rms) << n << " normals: a sample is never exactly isotropic";
  }
}

// Spheres at given centres in a fixed 1 m cube, their contacts computed.
vt::Simulation network(const std::vector<Vec3>& centres) {
  vt::Simulation sim;
  sim.particles.resize(centres.size());
  sim.particles.density = 1000.0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    sim.particles.set_sphere(i, centres[i], 0.01);
    sim.particles.id[i] = static_cast<std::int32_t>(i);
  }
  sim.cell = vt::Cell::cube(1.0, vt::WallMode::Fixed);
  sim.neighbors = vt::NeighborList(1e-3);
  sim.neighbors.rebuild(sim.particles, sim.cell, sim.material, sim.pairs, sim.wall_contacts);
  vt::compute_pair_forces(sim.pairs, sim.particles, 0.3, 1e-6);
  vt::compute_wall_forces(sim.wall_contacts, sim.particles, sim.cell, 0.0, 1e-6);
  return sim;
}

TEST(Network, CountsTheRattlersAndTheMechanicalCoordination) {
  const double d = 0.0199;  // centre distance of touching spheres (r = 0.01)
  const std::vector<Vec3> centres = {
      Vec3(0.5, 0.5, 0.5),                                                // alone: 0 contacts
      Vec3(0.2, 0.2, 0.2), Vec3(0.2 + d, 0.2, 0.2),                       // a pair: 1 each
      Vec3(0.7, 0.7, 0.7), Vec3(0.7 + d, 0.7, 0.7), Vec3(0.7 + 2 * d, 0.7, 0.7),  // a chain
      Vec3(0.3, 0.8, 0.0099), Vec3(0.3 + d, 0.8, 0.0099),  // a pair on the z-low wall: 2 each
  };
  const vt::Simulation sim = network(centres);
  const vt::Network net = vt::analyze_network(sim, 0.3);
  // N = 8; pair contacts C = 1 + 2 + 1 = 4; N_0 = 1 (the lone sphere); N_1 =
  // 4 (the free pair, the chain's ends); the chain's middle and the two on
  // the wall have 2 (walls count).
  EXPECT_DOUBLE_EQ(net.rattler_fraction, 5.0 / 8.0);
  EXPECT_DOUBLE_EQ(net.mechanical_coordination, (2.0 * 4.0 - 4.0) / (8.0 - 1.0 - 4.0));
  // The first step of every contact sticks: nothing slides.
  EXPECT_EQ(net.sliding_fraction, 0.0);
  // All four pair normals are along x: a = 5, F_zz = 0.
  EXPECT_NEAR(net.contacts.anisotropy, 5.0, 1e-9);
  EXPECT_NEAR(net.contacts.zz, 0.0, 1e-12);
}

TEST(DynamicResponse, FirstHarmonicOfASyntheticSeries) {
  const double f = 125.0, omega = 2.0 * std::numbers::pi * f;
  // 20 samples per period, and 23.7 (a non-integral count): the fit is
  // exact for a pure harmonic either way.
  for (const double per_period : {20.0, 23.7}) {
    std::vector<double> t, y;
    for (int j = 0; j * (1.0 / per_period) < 1.0; ++j) {
      t.push_back(j / (per_period * f));
      y.push_back(3.0 + 2.0 * std::sin(omega * t.back() + 0.4));
    }
    const vt::Harmonic h = vt::first_harmonic(t, y, omega);
    EXPECT_NEAR(h.mean, 3.0, 1e-12) << per_period;
    EXPECT_NEAR(h.amplitude, 2.0, 1e-12) << per_period;
    EXPECT_NEAR(h.phase, 0.4, 1e-12) << per_period;
  }
}

TEST(DynamicResponse, PeriodsGiveTheModulusAndTheLagOfStrainBehindStress) {
  // Stress sigma_0 + S sin(w t + 30 deg), compressive strain E sin(w t): a
  // modulus S / E and a loss angle of 30 degrees, period after period.
  const double f = 50.0, omega = 2.0 * std::numbers::pi * f, t0 = 1.25;
  const double s_mean = 9e4, s_amp = 1.5e4, e_amp = 1e-3, lag = 30.0;
  vt::PeriodSamples samples;
  std::vector<vt::PeriodResponse> rows;
  for (int j = 0; j <= 3 * 20; ++j) {
    const double t = t0 + j / (20.0 * f);
    const double sigma = s_mean + s_amp * std::sin(omega * (t - t0) + lag * std::numbers::pi / 180);
    const double eps_z = -e_amp * std::sin(omega * (t - t0));  // compression negative
    if (const auto r = vt::add_period_sample(samples, f, t0, {t, sigma, eps_z, 0.001 * j, 0.1, 0.2,
                                                                 0.5 + 0.01 * j, 1e-4}))
      rows.push_back(*r);
  }
  ASSERT_EQ(rows.size(), 3u);  // the sample at 3 T starts the fourth period
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const vt::PeriodResponse& r = rows[k];
    EXPECT_EQ(r.period, static_cast<std::int64_t>(k));
    EXPECT_EQ(r.samples, 20);
    EXPECT_NEAR(r.t_start, t0 + static_cast<double>(k) / f, 1e-12);
    EXPECT_NEAR(r.sigma_z_mean, s_mean, 1e-6);
    EXPECT_NEAR(r.sigma_z_amplitude, s_amp, 1e-6);
    EXPECT_NEAR(r.eps_z_amplitude, e_amp, 1e-15);
    EXPECT_NEAR(r.phase_lag_deg, lag, 1e-9);
    EXPECT_NEAR(r.dynamic_modulus, s_amp / e_amp, 1e-3);
    EXPECT_NEAR(r.loss_factor, std::tan(lag * std::numbers::pi / 180), 1e-12);
    EXPECT_NEAR(r.sliding_fraction_mean, 0.1, 1e-15);
    // The period's own samples j = 20 k .. 20 k + 19.
    EXPECT_NEAR(r.granular_temperature_mean, 0.5 + 0.01 * (20.0 * static_cast<double>(k) + 9.5),
                1e-12);
    EXPECT_NEAR(r.inertial_number_mean, 1e-4, 1e-18);
  }
}

TEST(DynamicResponse, APeriodBegunWithoutTheFieldVariablesHasNoMeanOfThem) {
  // A checkpoint of a version before them resumes mid-period: the samples
  // it carried have no temperature, so that period's mean is NaN, not a
  // mean over part of it; the next period has them all.
  const double f = 50.0, t0 = 0.0;
  vt::PeriodSamples samples;
  for (int j = 0; j < 5; ++j) {
    samples.t.push_back(j / (20.0 * f));
    for (auto* v : {&samples.sigma_z, &samples.eps_z, &samples.eps_v, &samples.sliding_fraction,
                    &samples.fabric_anisotropy})
      v->push_back(0.0);
  }
  std::vector<vt::PeriodResponse> rows;
  for (int j = 5; j <= 40; ++j)
    if (const auto r = vt::add_period_sample(samples, f, t0, {.t = j / (20.0 * f),
                                                              .granular_temperature = 2.0}))
      rows.push_back(*r);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(std::isnan(rows[0].granular_temperature_mean));
  EXPECT_EQ(rows[1].granular_temperature_mean, 2.0);
}

}  // namespace
