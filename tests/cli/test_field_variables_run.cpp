// The field's variables as a run reports them: the series' inertial number
// against the cell's strain rate read from its own strains, the summary's
// values at A against the series, the periods' means against their rows,
// and the vibration's dimensionless variables against the walls' measured
// motion (docs/studies.md, "What controls the weakening").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace {

using namespace vt_cli_test;

constexpr double kPressure = 4e4, kDensity = 1000.0, kDiameter = 0.02;  // configs/small.toml

struct FieldRun {
  SeriesData series, periods;
  Json summary;
};

FieldRun run_small(const ScratchDir& dir, const std::vector<std::string>& sets) {
  const std::string out = dir.file("out");
  std::vector<std::string> args{"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1"};
  for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
  const CliResult r = run_cli(dir, args);
  EXPECT_EQ(r.code, 0) << r;
  return {read_series(out + "/results.h5"), read_series(out + "/results.h5", "periods"),
          read_json(out + "/summary.json")};
}

double variable(const Json& summary, const char* name) {
  return summary.at("vibration_variables").at(name).number();
}

}  // namespace

TEST(FieldVariablesRun, SeriesSummaryAndPeriodsAgreeWithTheWallsMotion) {
  const ScratchDir dir;
  const FieldRun run = run_small(dir, {});
  const auto& col = run.series.columns;
  const std::vector<double>& t = col.at("t");
  const std::vector<double>& phase = col.at("phase");
  const std::vector<double>& inertial = col.at("inertial_number");

  // In the shear the inertial number is the equivalent rate of the cell's
  // own strains (finite differences of eps_x,y,z between rows) times d over
  // sqrt(p / rho): on average over the stage within 5 % (the column takes
  // each row's instantaneous wall velocities, the lateral servo's jitter).
  double measured = 0.0, from_strains = 0.0;
  for (std::size_t r = 1; r < t.size(); ++r) {
    if (phase[r] != 2 || phase[r - 1] != 2) continue;
    double rate[3], trace = 0.0;
    for (int k = 0; k < 3; ++k) {
      const std::vector<double>& eps = col.at(std::string("eps_") + "xyz"[k]);
      rate[k] = (eps[r] - eps[r - 1]) / (t[r] - t[r - 1]);
      trace += rate[k] / 3.0;
    }
    double squares = 0.0;
    for (const double k : rate) squares += (k - trace) * (k - trace);
    from_strains += std::sqrt(2.0 / 3.0 * squares) * kDiameter / std::sqrt(col.at("p")[r] / kDensity);
    measured += inertial[r];
  }
  ASSERT_GT(from_strains, 0.0);
  EXPECT_NEAR(measured / from_strains, 1.0, 0.05);

  // The summary's values at A are the series' last shear row.
  std::size_t a = 0;
  while (a + 1 < phase.size() && phase[a + 1] != 3) ++a;
  for (const char* name : {"granular_temperature", "inertial_number", "contact_strain"})
    EXPECT_EQ(run.summary.at(std::string(name) + "_A").number(), col.at(name)[a]) << name;
  // The vibration agitates the packing: its temperature at B is two
  // orders above the quasi-static shear's (120x on small.toml).
  EXPECT_GT(run.summary.at("granular_temperature_B").number(),
            30.0 * run.summary.at("granular_temperature_A").number());
  const double contact_strain_a = run.summary.at("contact_strain_A").number();
  EXPECT_GT(contact_strain_a, 1e-4);
  EXPECT_LT(contact_strain_a, 1e-2);

  // Each period's mean temperature is its rows' mean.
  const double f = 125.0, t0 = t[a];
  const std::vector<double>& starts = run.periods.columns.at("t_start");
  ASSERT_GE(starts.size(), 3u);
  for (std::size_t k = 0; k < starts.size(); ++k) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t r = a + 1; r < t.size(); ++r)
      if (std::floor((t[r] - t0) * f + 1e-3) == static_cast<double>(k))
        sum += col.at("granular_temperature")[r], ++n;
    ASSERT_GT(n, 0);
    EXPECT_NEAR(run.periods.columns.at("granular_temperature_mean")[k], sum / n, 1e-12 * sum / n)
        << "period " << k;
  }

  // The vibration's variables. The strain amplitude is the imposed one; the
  // wall displacement amplitude is half the z walls' measured swing (each
  // wall moves l eps(t) / 2, eps from 0 to 2 eps_a), to the rows' sampling.
  const double omega = 2.0 * std::numbers::pi * f, eps_a = 0.735 / omega;
  EXPECT_DOUBLE_EQ(variable(run.summary, "strain_amplitude"), eps_a);
  const std::vector<double>& wall = col.at("wall_z_high");
  const auto [low, high] = std::minmax_element(wall.begin() + static_cast<std::ptrdiff_t>(a),
                                               wall.end());
  const double swing = 0.5 * (*high - *low);
  const double displacement = variable(run.summary, "displacement") * kDiameter;
  EXPECT_NEAR(displacement, swing, 0.03 * swing);
  // Velocity and acceleration are the same harmonic's, scaled by the
  // confinement's velocity sqrt(P / rho) and by P / (rho d).
  EXPECT_NEAR(variable(run.summary, "velocity"), omega * displacement / std::sqrt(kPressure / kDensity),
              1e-12);
  EXPECT_NEAR(variable(run.summary, "acceleration"),
              kDensity * kDiameter * omega * omega * displacement / kPressure, 1e-12);
  EXPECT_DOUBLE_EQ(variable(run.summary, "strain_over_contact_strain"), eps_a / contact_strain_a);
}

TEST(FieldVariablesRun, AnAxialStressVibrationReportsTheStrainItDelivered) {
  // Stress-controlled: the strain amplitude is not imposed but the mean of
  // the periods' first harmonics once the servo has settled (third period on).
  const ScratchDir dir;
  const FieldRun run = run_small(dir, {"vibration.mode=\"axial_stress\"",
                                       "vibration.stress_amplitude=10000"});
  const std::vector<double>& amplitude = run.periods.columns.at("eps_z_amplitude");
  ASSERT_GE(amplitude.size(), 3u);
  double sum = 0.0;
  for (std::size_t k = 2; k < amplitude.size(); ++k) sum += amplitude[k];
  const double delivered = sum / static_cast<double>(amplitude.size() - 2);
  EXPECT_GT(delivered, 0.0);
  EXPECT_NEAR(variable(run.summary, "strain_amplitude"), delivered, 1e-12 * delivered);
}
