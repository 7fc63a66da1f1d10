// Grain sizes (docs/model.md section 7): a sieve curve read with its errors named by line,
// spheres drawn by mass that reproduce their curve within the sampling
// error, the statistics of a sample, the polydisperse cloud against an
// O(N^2) overlap check, and the automatic cell at the reference's fraction.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "setup/grain_sizes.hpp"
#include "setup/packing.hpp"
#include "setup/specimen.hpp"

namespace {

namespace fs = std::filesystem;

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path path = fs::temp_directory_path() / ("vt-grain-" + name);
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(const std::string& text) {
  try {
    vt::read_gradation_csv(write_file("bad.csv", text));
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// A well-graded sand-like curve: 10 % below 4 mm, 60 % below 10 mm, all below 16 mm.
const char* kCurve =
    "diameter_m,percent_passing\n# a comment\n0.002,0\n0.004,10\n0.010,60\n0.016,100\n";

TEST(GradationFile, ReadsItsPointsAndRefusesBadCurvesNamingTheLine) {
  const vt::Gradation g = vt::read_gradation_csv(write_file("curve.csv", kCurve));
  EXPECT_EQ(g.diameter, (std::vector<double>{0.002, 0.004, 0.010, 0.016}));
  EXPECT_EQ(g.passing, (std::vector<double>{0.0, 10.0, 60.0, 100.0}));

  const std::string decreasing = error_of("0.002,0\n0.004,50\n0.010,40\n0.016,100\n");
  EXPECT_NE(decreasing.find("bad.csv:3:"), std::string::npos) << decreasing;
  EXPECT_NE(decreasing.find("not monotonic"), std::string::npos) << decreasing;
  const std::string unsorted = error_of("0.004,0\n0.002,50\n0.016,100\n");
  EXPECT_NE(unsorted.find("bad.csv:2:"), std::string::npos) << unsorted;
  const std::string short_of_all = error_of("0.002,0\n0.010,95\n");
  EXPECT_NE(short_of_all.find("bad.csv:2:"), std::string::npos) << short_of_all;
  EXPECT_NE(short_of_all.find("must reach 100 %"), std::string::npos) << short_of_all;
  const std::string zero = error_of("0,0\n0.010,100\n");
  EXPECT_NE(zero.find("bad.csv:1:"), std::string::npos) << zero;
  EXPECT_NE(zero.find("must be positive"), std::string::npos) << zero;
  EXPECT_NE(error_of("0.002,0\n0.004,abc\n").find("bad.csv:2:"), std::string::npos);
  EXPECT_NE(error_of("0.002,-1\n0.004,100\n").find("[0, 100]"), std::string::npos);
  EXPECT_NE(error_of("").find("no points"), std::string::npos);
}

// The mass fraction of a sample below diameter d, %.
double mass_passing(const std::vector<double>& radii, double d) {
  double below = 0.0, total = 0.0;
  for (const double r : radii) {
    const double m = r * r * r;
    total += m;
    if (2.0 * r <= d) below += m;
  }
  return 100.0 * below / total;
}

TEST(GradationDraw, ASampleFollowsItsCurveByMassWithinTheSamplingError) {
  const vt::Gradation g = vt::read_gradation_csv(write_file("curve.csv", kCurve));
  const std::int64_t n = 20000;
  const std::vector<double> radii = vt::draw_radii(g, n, 11);
  ASSERT_EQ(radii.size(), static_cast<std::size_t>(n));
  for (const double r : radii) {
    EXPECT_GE(2.0 * r, 0.002 * (1 - 1e-12));
    EXPECT_LE(2.0 * r, 0.016 * (1 + 1e-12));
  }
  // The mass passing at each sieve and between them: a mass fraction p of
  // N draws (by number, mass-weighted) scatters by about
  // sqrt(p (1 - p) / N_eff); 1.5 points is several standard errors here.
  for (const double d : {0.003, 0.004, 0.006, 0.008, 0.010, 0.013}) {
    SCOPED_TRACE(d);
    double expected = 0.0;
    for (std::size_t k = 0; k + 1 < g.diameter.size(); ++k)
      if (d >= g.diameter[k] && d <= g.diameter[k + 1])
        expected = g.passing[k] + (d - g.diameter[k]) / (g.diameter[k + 1] - g.diameter[k]) *
                                      (g.passing[k + 1] - g.passing[k]);
    EXPECT_NEAR(mass_passing(radii, d), expected, 1.5);
  }
  const vt::GrainStatistics s = vt::grain_statistics(radii);
  EXPECT_NEAR(s.d10, 0.004, 0.0003);
  EXPECT_NEAR(s.d60, 0.010, 0.0004);
  EXPECT_NEAR(s.uniformity, 2.5, 0.25);
  // The expected sphere volume of the curve, against the sample's mean.
  double mean_cube = 0.0;
  for (const double r : radii) mean_cube += 8.0 * r * r * r;
  mean_cube /= static_cast<double>(n);
  EXPECT_NEAR(mean_cube / vt::mean_diameter_cubed(g), 1.0, 0.03);
  // Deterministic from the seed, and another seed is another sample.
  EXPECT_EQ(vt::draw_radii(g, 100, 11), vt::draw_radii(g, 100, 11));
  EXPECT_NE(vt::draw_radii(g, 100, 11), vt::draw_radii(g, 100, 12));
}

TEST(GradationDraw, OneSizeAndAUniformRangeHaveTheirClosedForms) {
  vt::Config::Particles p;
  p.radius = 0.01;
  const std::vector<double> mono = vt::draw_radii(vt::gradation_of(p), 50, 1);
  EXPECT_TRUE(std::all_of(mono.begin(), mono.end(), [](double r) { return r == 0.01; }));
  const vt::GrainStatistics s = vt::grain_statistics(mono);
  EXPECT_EQ(s.d10, 0.02);
  EXPECT_EQ(s.d50, 0.02);
  EXPECT_EQ(s.uniformity, 1.0);
  // Uniform by mass on [d0, d1]: D_x = d0 + x (d1 - d0), so Cu = D60 / D10.
  p.size_distribution = vt::SizeDistribution::uniform;
  p.radius_min = 0.004;
  p.radius_max = 0.012;
  const vt::GrainStatistics u = vt::grain_statistics(vt::draw_radii(vt::gradation_of(p), 40000, 3));
  EXPECT_NEAR(u.d10, 0.008 + 0.1 * 0.016, 2.5e-4);
  EXPECT_NEAR(u.d50, 0.008 + 0.5 * 0.016, 2.5e-4);
  EXPECT_NEAR(u.uniformity, (0.008 + 0.6 * 0.016) / (0.008 + 0.1 * 0.016), 0.04);
  // The number density goes as d^-3: the mean of d^3 is (d1 - d0) / (d0^-2 - d1^-2) * 2.
  const double d0 = 0.008, d1 = 0.024;
  EXPECT_NEAR(vt::mean_diameter_cubed(vt::gradation_of(p)),
              (d1 - d0) / (0.5 * (1 / (d0 * d0) - 1 / (d1 * d1))), 1e-18);
}

TEST(PolydisperseCloud, NoTwoSpheresOverlapAndAllAreInTheCube) {
  std::vector<double> radii;
  for (int k = 0; k < 600; ++k) radii.push_back(0.004 + 0.008 * ((k * 37) % 101) / 100.0);
  std::sort(radii.begin(), radii.end(), std::greater<>());
  const double size = 0.2;
  const auto cloud = vt::random_cloud(radii, size, 5);
  ASSERT_EQ(cloud.size(), radii.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(cloud[i].radius, radii[i]);  // in the order given
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(cloud[i].position[k] - cloud[i].radius, 0.0);
      EXPECT_LE(cloud[i].position[k] + cloud[i].radius, size);
    }
    for (std::size_t j = 0; j < i; ++j)  // the O(N^2) oracle
      ASSERT_GE((cloud[i].position - cloud[j].position).norm(), cloud[i].radius + cloud[j].radius)
          << i << " overlaps " << j;
  }
  // Equal radii give the cloud of the equal-sphere form, bit for bit.
  const auto a = vt::random_cloud(std::vector<double>(150, 0.01), 0.17, 9);
  const auto b = vt::random_cloud(150, 0.01, 0.17, 9);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].position, b[i].position);
}

TEST(AutomaticCell, HoldsAnySampleAtTheReferenceInitialFraction) {
  const double reference = 1200 * 4.0 / 3.0 * std::numbers::pi * 1e-6 / (0.3 * 0.3 * 0.3);
  EXPECT_NEAR(vt::kReferenceCloudFraction, reference, 1e-15);
  EXPECT_NEAR(vt::auto_cell_size(1200 * 4.0 / 3.0 * std::numbers::pi * 1e-6), 0.3, 1e-15);
  for (const char* distribution : {"count = 2400", "size_distribution = \"uniform\"\nradius_min = "
                                                   "0.005\nradius_max = 0.01\ncount = 900"}) {
    SCOPED_TRACE(distribution);
    const vt::Config c = vt::parse_config(
        std::string("[particles]\n") + distribution + "\n[cell]\nsize = \"auto\"\n", "auto.toml");
    const vt::Simulation sim = vt::build_simulation(c);
    double solid = 0.0;
    for (const double r : sim.particles.radius) solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    EXPECT_NEAR(solid / sim.cell.volume(), reference, 1e-12);
    // dt from the smallest sphere, the skin in its units.
    double r_min = 1.0;
    for (const double r : sim.particles.radius) r_min = std::min(r_min, r);
    EXPECT_DOUBLE_EQ(sim.dt, c.integrator.dt_fraction * r_min *
                                 std::sqrt(c.particles.density / c.particles.young));
  }
}

}  // namespace
