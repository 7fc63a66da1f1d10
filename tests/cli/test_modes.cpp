// `vibrotriax modes` on the reference specimen at point A: the first axial
// mode against the wave the specimen's own small-strain modulus carries
// between its two held walls, its independence of the pulse, and the
// states it refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace {

using namespace vt_cli_test;

const std::string kPaperConfig = std::string(VT_SOURCE_DIR) + "/configs/paper.toml";

double first_mode(const std::string& dir) {
  return read_json(dir + "/modes.json").at("first_mode_hz").number();
}

}  // namespace

TEST(Modes, TheFirstAxialModeIsTheWaveOfTheSmallStrainModulusBetweenTheHeldWalls) {
  const ScratchDir dir;
  const std::string run = dir.file("run");
  const CliResult r = run_cli(dir, {"run", kPaperConfig, "--out", run, "--quiet", "--threads", "1",
                                    "--set", "vibration.enabled=false"});
  ASSERT_EQ(r.code, 0) << r;
  const CliResult m = run_cli(dir, {"modes", run, "--quiet", "--threads", "1"});
  ASSERT_EQ(m.code, 0) << m;
  EXPECT_TRUE(contains(m.out, "first axial mode at point-A (z walls): f_1 = ")) << m;
  const std::string modes = run + "/modes-point-A";
  const Json json = read_json(modes + "/modes.json");
  const double f1 = first_mode(modes), zeta = json.at("damping_ratio").number();
  EXPECT_GT(zeta, 0.05);
  EXPECT_LT(zeta, 0.6);
  // Its figure: the response with the mode's envelope.
  const CliResult plot = run_cli(dir, {"plot", modes});
  ASSERT_EQ(plot.code, 0) << plot;
  EXPECT_GT(fs::file_size(modes + "/figures/ring_down.png"), 20000u);

  // The small-strain Young's modulus at A: a strain amplitude of 1e-5 at
  // 125 Hz (A_v = 2 pi 125 1e-5), the periods' dynamic modulus from the
  // third on. Symmetric wall motion drives the rod's first antisymmetric
  // mode between two held ends, f = c / H, with c = sqrt(E / rho_b) for a
  // free side and up to sqrt(1.5 E / rho_b) for a side held by its own
  // inertia (the constrained modulus at a Poisson ratio near 0.3).
  const std::string small = dir.file("small");
  const CliResult v = run_cli(dir, {"run", "--from-checkpoint", run + "/checkpoints/point-A.h5",
                                    "--out", small, "--quiet", "--threads", "1", "--set",
                                    "vibration.enabled=true", "--set",
                                    "vibration.amplitude=0.007854", "--set",
                                    "vibration.duration=0.04", "--set",
                                    "vibration.window_periods=2"});
  ASSERT_EQ(v.code, 0) << v;
  const SeriesData periods = read_series(small + "/results.h5", "periods");
  const std::vector<double>& modulus = periods.columns.at("dynamic_modulus");
  ASSERT_GE(modulus.size(), 4u);
  double young = 0.0;
  for (std::size_t k = 2; k < modulus.size(); ++k)
    young += modulus[k] / static_cast<double>(modulus.size() - 2);
  const SeriesData series = read_series(small + "/results.h5");
  const double height = series.columns.at("wall_z_high")[0] - series.columns.at("wall_z_low")[0];
  const double bulk_density = 1000.0 * (1.0 - series.columns.at("porosity")[0]);
  const double free_side = std::sqrt(young / bulk_density) / height;
  EXPECT_GT(f1, 0.95 * free_side) << "f_1 " << f1 << " Hz, c/H " << free_side << " Hz";
  EXPECT_LT(f1, 1.5 * free_side) << "f_1 " << f1 << " Hz, c/H " << free_side << " Hz";

  // A third of the pulse's strain, a pulse of a set frequency: the same mode.
  const CliResult weaker = run_cli(dir, {"modes", run, "--quiet", "--threads", "1", "--strain",
                                         "3e-6", "--pulse-frequency", "2500", "--out",
                                         dir.file("weaker")});
  ASSERT_EQ(weaker.code, 0) << weaker;
  EXPECT_NEAR(first_mode(dir.file("weaker")), f1, 0.03 * f1);

  // Only a stage end's state: the final one is refused, naming why; a
  // checkpoint file needs somewhere to write.
  const CliResult final_state = run_cli(dir, {"modes", run + "/checkpoints/final.h5", "--out",
                                              dir.file("final"), "--quiet"});
  EXPECT_EQ(final_state.code, 2) << final_state;
  EXPECT_TRUE(contains(final_state.err, "end of compaction or at point A")) << final_state;
  const CliResult no_out = run_cli(dir, {"modes", run + "/checkpoints/point-A.h5", "--quiet"});
  EXPECT_EQ(no_out.code, 2) << no_out;
  EXPECT_TRUE(contains(no_out.err, "needs --out")) << no_out;
  const CliResult missing = run_cli(dir, {"modes", dir.file("nothing"), "--quiet"});
  EXPECT_EQ(missing.code, 2) << missing;
  EXPECT_TRUE(contains(missing.err, "no such run directory or checkpoint file")) << missing;
  // A run directory without the state asked for names the checkpoint.
  const CliResult no_state = run_cli(dir, {"modes", small, "--at", "end-compaction", "--quiet"});
  EXPECT_EQ(no_state.code, 2) << no_state;
  EXPECT_TRUE(contains(no_state.err, "end-compaction.h5")) << no_state;
}

TEST(Modes, APeriodicCellHasNoWaveBetweenWallsAndIsRefused) {
  const ScratchDir dir;
  const std::string run = dir.file("run");
  const CliResult r = run_cli(dir, {"run", kSmallConfig, "--out", run, "--quiet", "--threads", "1",
                                    "--set", "cell.boundary=\"periodic\"", "--set",
                                    "vibration.enabled=false"});
  ASSERT_EQ(r.code, 0) << r;
  const CliResult m = run_cli(dir, {"modes", run, "--quiet", "--threads", "1"});
  EXPECT_EQ(m.code, 2) << m;
  EXPECT_TRUE(contains(m.err, "a periodic cell strains homogeneously")) << m;
  EXPECT_FALSE(fs::exists(run + "/modes-point-A/modes.json"));
}
