// Sweeps over any key through the real binary (docs/model.md section 7): the fork level each
// key calls for (a friction sweep shares the compaction, a pressure sweep
// nothing, an axis sweep point A), every case bitwise the standalone run of
// its config at each level, string-valued keys in the tables, the first
// form of the file giving the same cases as its grid equivalent, and the
// errors of a bad grid or zip before anything runs.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "config/config.hpp"
#include "engine/contact_law.hpp"
#include "protocol/fork_points.hpp"
#include "setup/grain_sizes.hpp"
#include "setup/specimen.hpp"
#include "study/sweep.hpp"

namespace {

using namespace vt_cli_test;

std::string write_sweep(const ScratchDir& dir, const std::string& body,
                        const std::string& name = "sweep.toml") {
  const std::string path = dir.file(name);
  write_file(path, "[sweep]\nbase = \"" + kSmallConfig + "\"\n" + body);
  return path;
}

// The results of a summary that must not depend on where the run forked.
const char* kResults[] = {"phi_A_deg",      "phi_B_deg",       "delta_phi_deg",
                          "sigma_z_A",      "sigma_z_B",       "eps_z_A",
                          "eps_v_A",        "eps_v_B",         "delta_eps_v",
                          "total_steps",    "permanent_axial_strain",
                          "permanent_volumetric_strain",       "compaction_stress_error",
                          "lateral_stress_mean_final"};

// Case `k` of a finished sweep against `run` of its config with `sets`.
void expect_standalone_bits(const ScratchDir& dir, const std::string& out, int k,
                            const std::vector<std::string>& sets) {
  std::vector<std::string> args = {"run", kSmallConfig, "--out", dir.file("alone-" + std::to_string(k)),
                                   "--quiet", "--threads", "1"};
  for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
  const CliResult alone = run_cli(dir, args);
  ASSERT_EQ(alone.code, 0) << alone;
  const Json expected = read_json(dir.file("alone-" + std::to_string(k)) + "/summary.json");
  const Json got = read_json(out + "/case-" + std::to_string(k) + "/summary.json");
  for (const char* key : kResults) EXPECT_EQ(got.at(key).text, expected.at(key).text) << key;
}

TEST(SweepForkLevel, EachKeyStartsToMatterAtItsStage) {
  using vt::ProtocolPoint;
  const vt::Config reference;
  EXPECT_EQ(vt::shared_fork_point({"vibration.amplitude"}, reference), ProtocolPoint::PointA);
  EXPECT_EQ(vt::shared_fork_point({"vibration.axis", "output.sample_every"}, reference), ProtocolPoint::PointA);
  EXPECT_EQ(vt::shared_fork_point({"particles.friction"}, reference), ProtocolPoint::EndOfCompaction);
  EXPECT_EQ(vt::shared_fork_point({"shear.inertial_number", "vibration.frequency"}, reference),
            ProtocolPoint::EndOfCompaction);
  EXPECT_EQ(vt::shared_fork_point({"compaction.pressure"}, reference), ProtocolPoint::Start);
  EXPECT_EQ(vt::shared_fork_point({"particles.young", "vibration.amplitude"}, reference), ProtocolPoint::Start);
  EXPECT_EQ(vt::shared_fork_point({"particles.count"}, reference), ProtocolPoint::Start);
  // The contact laws act from the first contact: their sweeps fork from the
  // start (the packing itself depends on them).
  for (const char* key : {"particles.contact_law", "particles.restitution", "particles.poisson",
                          "particles.rolling_friction", "particles.rolling_damping",
                          "particles.mindlin_rescale", "cell.wall_poisson"})
    EXPECT_EQ(vt::shared_fork_point({key, "vibration.amplitude"}, reference), ProtocolPoint::Start) << key;
  // So does the boundary, and the periodic servo's cap (the compaction
  // reads it).
  for (const char* key : {"cell.boundary", "servo.max_strain_rate"})
    EXPECT_EQ(vt::shared_fork_point({key}, reference), ProtocolPoint::Start) << key;
}

TEST(SweepForkLevel, AFrictionSweepSharesTheCompactionAndReRunsTheShear) {
  const ScratchDir dir;
  const std::string sweep = write_sweep(dir, "grid = { \"particles.friction\" = [0.2, 0.45] }\n");
  const CliResult list = run_cli(dir, {"sweep", sweep, "--list"});
  ASSERT_EQ(list.code, 0) << list;
  EXPECT_TRUE(contains(list.out, "forked from the end of compaction")) << list;
  const std::string out = dir.file("out");
  const CliResult r = run_cli_bounded(dir, {"sweep", sweep, "--out", out, "--jobs", "2"}, 300.0);
  ASSERT_EQ(r.code, 0) << r;
  // The base ran the compaction alone and stopped there.
  const Json base = read_json(out + "/seed-1/base/summary.json");
  EXPECT_EQ(base.at("status").text, "stopped");
  EXPECT_EQ(base.at("stopped_at").text, "the end of compaction");
  EXPECT_TRUE(fs::exists(out + "/seed-1/base/checkpoints/end-compaction.h5"));
  EXPECT_FALSE(fs::exists(out + "/seed-1/base/checkpoints/point-A.h5"));
  // Friction changes the shear: phi_A differs between the cases.
  const Json a = read_json(out + "/case-0/summary.json"), b = read_json(out + "/case-1/summary.json");
  EXPECT_LT(std::stod(a.at("phi_A_deg").text), std::stod(b.at("phi_A_deg").text));
  expect_standalone_bits(dir, out, 1, {"particles.friction=0.45"});
  const std::string csv = read_file(out + "/sweep.csv");
  EXPECT_TRUE(contains(csv, "case,seed,particles.friction,A_v,f_v")) << csv;
}

TEST(SweepForkLevel, APressureSweepRunsEveryCaseWhole) {
  const ScratchDir dir;
  const std::string sweep =
      write_sweep(dir, "zip = { \"compaction.pressure\" = [2e4, 8e4] }\n");
  const std::string out = dir.file("out");
  const CliResult r = run_cli_bounded(dir, {"sweep", sweep, "--out", out, "--jobs", "2"}, 300.0);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, "forked from the start")) << r;
  EXPECT_FALSE(fs::exists(out + "/seed-1")) << "no base: the cases share nothing";
  expect_standalone_bits(dir, out, 0, {"compaction.pressure=2e4"});
}

TEST(SweepForkLevel, AnAxisSweepForksAtPointAWithTheAxisNamedInTheTables) {
  const ScratchDir dir;
  const std::string sweep = write_sweep(dir, "grid = { \"vibration.axis\" = [\"x\", \"z\"] }\n");
  const std::string out = dir.file("out");
  const CliResult r = run_cli_bounded(dir, {"sweep", sweep, "--out", out, "--jobs", "2"}, 300.0);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(fs::exists(out + "/seed-1/base/checkpoints/point-A.h5"));
  const std::vector<std::string> lines = lines_of(read_file(out + "/sweep.csv"));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1].rfind("0,1,x,", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("1,1,z,", 0), 0u) << lines[2];
  expect_standalone_bits(dir, out, 0, {"vibration.axis=x"});
  // The z case is the reference vibration.
  expect_standalone_bits(dir, out, 1, {});
}

TEST(SweepFile, TheFirstFormGivesTheCasesOfItsGridEquivalent) {
  const ScratchDir dir;
  const vt::Sweep old_form = vt::load_sweep(write_sweep(
      dir, "vary = \"frequency\"\nfrequencies = [100.0, 160.0]\nstrain_amplitude = 0.0009\n"
           "seeds = [1, 2]\n", "old.toml"));
  const vt::Sweep new_form = vt::load_sweep(write_sweep(
      dir, "set = [\"vibration.enabled = true\"]\nzip = { \"vibration.frequency\" = [100.0, 160.0] }\n"
           "strain_amplitude = 0.0009\nseeds = [1, 2]\n", "new.toml"));
  ASSERT_EQ(old_form.cases.size(), 4u);
  ASSERT_EQ(new_form.cases.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    SCOPED_TRACE(k);
    const vt::Config a = old_form.case_config(old_form.cases[k]);
    EXPECT_EQ(a, new_form.case_config(new_form.cases[k]));
    // A_v = 2 pi f_v A_d as the legacy form always computed it.
    EXPECT_EQ(a.vibration.amplitude, 2.0 * 3.141592653589793 * a.vibration.frequency * 0.0009);
  }
  EXPECT_EQ(old_form.fork_point, vt::ProtocolPoint::PointA);
  // Written out and read back: the same cases.
  write_file(dir.file("again.toml"), vt::sweep_file_text(old_form));
  const vt::Sweep again = vt::load_sweep(dir.file("again.toml"));
  ASSERT_EQ(again.cases.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_EQ(again.case_config(again.cases[k]), old_form.case_config(old_form.cases[k]));
  EXPECT_EQ(again.vary, vt::SweepForm::frequency);
}

TEST(SweepFile, AGridIsEveryCombinationTheLastKeyFastest) {
  const ScratchDir dir;
  // The keys in the file's order, not TOML's (alphabetical) one.
  const vt::Sweep sweep = vt::load_sweep(write_sweep(
      dir, "grid = { \"vibration.amplitude\" = {from = 0.2, to = 1.8, count = 3, spacing = "
           "\"log\"}, \"particles.friction\" = [0.1, 0.3] }\nseeds = [4]\n"));
  ASSERT_EQ(sweep.cases.size(), 6u);
  EXPECT_EQ(sweep.key_names(), (std::vector<std::string>{"vibration.amplitude", "particles.friction"}));
  const double amplitudes[] = {0.2, 0.6, 1.8};  // a geometric series
  for (std::size_t k = 0; k < 6; ++k) {
    const vt::Config c = sweep.case_config(sweep.cases[k]);
    EXPECT_EQ(c.particles.friction, k % 2 == 0 ? 0.1 : 0.3);
    EXPECT_NEAR(c.vibration.amplitude, amplitudes[k / 2], 1e-12);
    EXPECT_EQ(c.random.seed, 4);
  }
  EXPECT_EQ(sweep.fork_point, vt::ProtocolPoint::EndOfCompaction);
  // An integer key's range is rounded to integers.
  const vt::Sweep sizes = vt::load_sweep(write_sweep(
      dir, "grid = { \"particles.count\" = {from = 50, to = 200, count = 3, spacing = \"log\"} }\n"
           "set = [\"cell.size = \\\"auto\\\"\"]\n", "sizes.toml"));
  EXPECT_EQ(sizes.case_config(sizes.cases[1]).particles.count, 100);
}

struct BadSweep {
  std::string label, body, expected;
};

TEST(SweepErrors, ABadGridOrZipExitsTwoNamingTheKeyAndLine) {
  const std::vector<BadSweep> cases = {
      {"misspelt key", "grid = { \"particles.frictoin\" = [0.1, 0.2] }\n",
       "sweep.toml:3: sweep.grid: unknown key 'particles.frictoin'; did you mean "
       "'particles.friction'?"},
      {"unequal zip", "zip = { \"vibration.frequency\" = [50, 125, 250], \"vibration.amplitude\" = "
                      "[0.3, 0.7] }\n",
       "sweep.toml:3: sweep.zip lists of unequal length"},
      {"range without count", "grid = { \"vibration.amplitude\" = {from = 0.1, to = 1.0} }\n",
       "sweep.toml:3: sweep.grid.\"vibration.amplitude\" needs 'count'"},
      {"wrong type", "grid = { \"particles.count\" = [100.5] }\n",
       "key 'particles.count' must be an integer, got float"},
      {"unknown axis", "grid = { \"vibration.axis\" = [\"x\", \"w\"] }\n",
       "vibration.axis = \"w\" must be \"x\", \"y\" or \"z\""},
      {"both", "grid = { \"particles.friction\" = [0.1] }\nzip = { \"vibration.amplitude\" = [1.0] }\n",
       "sweep.zip and sweep.grid cannot both be given"},
      {"nothing varies", "seeds = [1, 2]\n", "sweep.grid or sweep.zip is needed"},
      {"A_d and A_v", "grid = { \"vibration.amplitude\" = [0.3] }\nstrain_amplitude = 0.001\n",
       "sweep.strain_amplitude sets vibration.amplitude"},
      {"stress amplitude too large", "set = [\"vibration.mode = \\\"axial_stress\\\"\"]\n"
                                     "grid = { \"vibration.stress_amplitude\" = [1e4, 5e4] }\n",
       "vibration.stress_amplitude = 50000.0 Pa must be below compaction.pressure"},
      {"empty list", "grid = { \"particles.friction\" = [] }\n", "must be a non-empty array"},
  };
  const ScratchDir dir;
  for (const BadSweep& c : cases) {
    SCOPED_TRACE(c.label);
    const CliResult r = run_cli(dir, {"sweep", write_sweep(dir, c.body), "--list"});
    EXPECT_EQ(r.code, 2) << r;
    EXPECT_TRUE(contains(r.err, c.expected)) << r;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << r;
  }
}

}  // namespace

namespace {

// Every sweep file we ship lists its cases, forked where its keys say.
TEST(ShippedSweeps, EachListsItsCasesForkedAtItsKeysStage) {
  const ScratchDir dir;
  const std::vector<std::pair<std::string, std::string>> files = {
      {"sweep-amplitude.toml", "27 cases, forked from point A"},
      {"sweep-frequency.toml", "24 cases, forked from point A"},
      {"sweep-axis.toml", "9 cases, forked from point A"},
      {"sweep-friction.toml", "15 cases, forked from the end of compaction"},
      {"sweep-inertial.toml", "15 cases, forked from the end of compaction"},
      {"sweep-pressure.toml", "15 cases, forked from the start"},
      {"sweep-stiffness.toml", "15 cases, forked from the start"},
      {"sweep-size.toml", "15 cases, forked from the start"},
      {"sweep-contact-law.toml", "6 cases, forked from the start"},
      {"sweep-rolling.toml", "15 cases, forked from the start"},
      {"sweep-frequency-hertz.toml", "24 cases, forked from point A"},
      {"sweep-compaction.toml", "15 cases, forked from the start"},
      {"sweep-compaction-yade.toml", "12 cases, forked from the start"},
      {"sweep-boundary.toml", "12 cases, forked from the start"},
      {"sweep-amplitude-periodic.toml", "27 cases, forked from point A"},
  };
  for (const auto& [file, header] : files) {
    SCOPED_TRACE(file);
    const CliResult r =
        run_cli(dir, {"sweep", std::string(VT_SOURCE_DIR) + "/configs/" + file, "--list"});
    ASSERT_EQ(r.code, 0) << r;
    EXPECT_TRUE(contains(lines_of(r.out).front(), header)) << r;
  }
  const CliResult study = run_cli(dir, {"study", "--list"});  // configs/study.toml by default
  ASSERT_EQ(study.code, 0) << study;
  EXPECT_TRUE(contains(study.out, "27 cases, forked from point A")) << study;
  EXPECT_TRUE(contains(study.out, "24 cases, forked from point A")) << study;
  const CliResult laws =
      run_cli(dir, {"study", std::string(VT_SOURCE_DIR) + "/configs/study-contact-laws.toml", "--list"});
  ASSERT_EQ(laws.code, 0) << laws;
  for (const char* line : {"6 cases, forked from the start", "15 cases, forked from the start",
                           "24 cases, forked from point A"})
    EXPECT_TRUE(contains(laws.out, line)) << laws;
  const CliResult boundary =
      run_cli(dir, {"study", std::string(VT_SOURCE_DIR) + "/configs/study-boundary.toml", "--list"});
  ASSERT_EQ(boundary.code, 0) << boundary;
  for (const char* line : {"12 cases, forked from the start", "27 cases, forked from point A"})
    EXPECT_TRUE(contains(boundary.out, line)) << boundary;
}

// configs/hertz.toml is the reference with only the law changed: every key
// but the law's own has the reference's value, and the restitution is the
// linear law's beta_n = 0.3 to two digits.
TEST(ShippedSamples, TheHertzConfigChangesOnlyTheLaw) {
  const std::string dir = std::string(VT_SOURCE_DIR) + "/configs/";
  const auto hertz = vt::key_values(vt::load_config(dir + "hertz.toml"));
  const auto paper = vt::key_values(vt::load_config(dir + "paper.toml"));
  ASSERT_EQ(hertz.size(), paper.size());
  std::vector<std::string> differing;
  for (std::size_t k = 0; k < hertz.size(); ++k)
    if (hertz[k].second != paper[k].second) differing.push_back(hertz[k].first);
  EXPECT_EQ(differing, (std::vector<std::string>{"particles.contact_law", "particles.restitution"}));
  const vt::Config c = vt::load_config(dir + "hertz.toml");
  EXPECT_NEAR(vt::damping_ratio_of(c.particles.restitution), 0.3, 0.005);
}

// The graded sample we ship is the curve of its file, within the sampling.
TEST(ShippedSamples, TheGradedConfigMakesItsCurve) {
  const vt::Config c = vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/graded.toml");
  const vt::Simulation sim = vt::build_simulation(c);
  const vt::GrainStatistics s = vt::grain_statistics(sim.particles.radius);
  EXPECT_NEAR(s.d10, 0.012, 0.0006);
  EXPECT_NEAR(s.d60, 0.016 + 25.0 / 27.0 * 0.004, 0.0006);
  EXPECT_NEAR(s.uniformity, s.d60 / s.d10, 1e-15);
}

}  // namespace
