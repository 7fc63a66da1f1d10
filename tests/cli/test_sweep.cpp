// Sweeps end to end through the real binary: the case list, validation of
// the sweep file, a small sweep on configs/small.toml (two seeds), bitwise
// equality of a case with the standalone run of its config, concurrent
// job-array tasks sharing one base, and sweep-collect with missing cases.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "python.hpp"

namespace {

using namespace vt_cli_test;

// A sweep file in `dir` over configs/small.toml.
std::string write_sweep(const ScratchDir& dir, const std::string& body,
                        const std::string& name = "sweep.toml") {
  const std::string path = dir.file(name);
  write_file(path, "[sweep]\nbase = \"" + kSmallConfig + "\"\n" + body);
  return path;
}

const char* kAmplitudeSweep =
    "vary = \"amplitude\"\namplitudes = [0.3, 0.735, 1.2]\nfrequency = 125.0\nseeds = [1, 2]\n";

double number(const std::string& text) { return std::strtod(text.c_str(), nullptr); }

std::string fmt_double(double x) {  // reads back to the same bits
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

// The case lines of `sweep --list`: case, seed, A_v, f_v, A_d, A_a.
std::vector<std::vector<double>> listed_cases(const std::string& out) {
  std::vector<std::vector<double>> cases;
  for (const std::string& line : lines_of(out)) {
    if (line.empty() || line[0] == '#' || line.rfind("case", 0) == 0) continue;
    std::istringstream in(line);
    std::vector<double> fields;
    for (double x; in >> x;) fields.push_back(x);
    EXPECT_EQ(fields.size(), 6u) << line;
    cases.push_back(fields);
  }
  return cases;
}

// The length of a 1-D dataset, -1 when it is missing.
long long dataset_length(const std::string& path, const std::string& name) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return -1;
  long long length = -1;
  if (H5Lexists(file, name.substr(0, name.find('/')).c_str(), H5P_DEFAULT) > 0) {
    const hid_t dataset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    if (dataset >= 0) {
      const hid_t space = H5Dget_space(dataset);
      length = H5Sget_simple_extent_npoints(space);
      H5Sclose(space);
      H5Dclose(dataset);
    }
  }
  H5Fclose(file);
  return length;
}

TEST(SweepList, AmplitudeCasesGoSeedBySeedWithTheirStrainAmplitude) {
  const ScratchDir dir;
  const CliResult r = run_cli(dir, {"sweep", write_sweep(dir, kAmplitudeSweep), "--list"});
  ASSERT_EQ(r.code, 0) << r;
  const auto cases = listed_cases(r.out);
  ASSERT_EQ(cases.size(), 6u) << r;
  const double amplitudes[] = {0.3, 0.735, 1.2};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(cases[k][0], static_cast<double>(k));
    EXPECT_EQ(cases[k][1], k < 3 ? 1.0 : 2.0);
    EXPECT_EQ(cases[k][2], amplitudes[k % 3]);  // printed in round-trip form
    EXPECT_EQ(cases[k][3], 125.0);
    EXPECT_NEAR(cases[k][4], amplitudes[k % 3] / (2 * std::numbers::pi * 125.0), 1e-15);
    EXPECT_NEAR(cases[k][5], amplitudes[k % 3] * 2 * std::numbers::pi * 125.0, 1e-9);
  }
}

TEST(SweepList, FrequencyCasesScaleTheRateAmplitudeAtFixedStrainAmplitude) {
  const ScratchDir dir;
  const double a_d = 0.735 / (2 * std::numbers::pi * 125.0);
  const CliResult r = run_cli(
      dir, {"sweep",
            write_sweep(dir, "vary = \"frequency\"\nfrequency_range = {from = 100.0, to = 400.0, "
                             "count = 3, spacing = \"log\"}\nstrain_amplitude = " +
                                 fmt_double(a_d) + "\n"),
            "--list"});
  ASSERT_EQ(r.code, 0) << r;
  const auto cases = listed_cases(r.out);
  ASSERT_EQ(cases.size(), 3u) << r;
  const double frequencies[] = {100.0, 200.0, 400.0};  // log spacing: a geometric series
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    EXPECT_NEAR(cases[k][3], frequencies[k], 1e-9);
    EXPECT_NEAR(cases[k][2], 2 * std::numbers::pi * frequencies[k] * a_d, 1e-12);
    EXPECT_NEAR(cases[k][4], a_d, 1e-15);
    EXPECT_EQ(cases[k][1], 1.0) << "the base's random.seed when no seeds are given";
  }
}

struct BadSweep {
  std::string label, body, expected;  // `expected`: part of the one error line
};

TEST(SweepErrors, EachBadSweepFileExitsTwoNamingTheKey) {
  const std::vector<BadSweep> cases = {
      {"no vary", "amplitudes = [1.0]\nfrequency = 125.0\n", "sweep.vary is missing"},
      {"bad vary", "vary = \"phase\"\n", "sweep.vary = \"phase\""},
      {"no values", "vary = \"amplitude\"\nfrequency = 125.0\n", "sweep.amplitudes"},
      {"both", "vary = \"amplitude\"\namplitudes = [1.0]\namplitude_range = {from = 0.1, to = 1.0,"
               " count = 3}\nfrequency = 125.0\n", "exactly one"},
      {"no frequency", "vary = \"amplitude\"\namplitudes = [1.0]\n", "sweep.frequency is missing"},
      {"wrong key for vary", "vary = \"amplitude\"\namplitudes = [1.0]\nfrequency = 125.0\n"
                             "strain_amplitude = 0.001\n", "sweep.strain_amplitude does not apply"},
      {"count", "vary = \"amplitude\"\namplitude_range = {from = 0.1, to = 1.0, count = 1}\n"
                "frequency = 125.0\n", "sweep.amplitude_range needs 'count'"},
      {"log from 0", "vary = \"amplitude\"\namplitude_range = {from = 0.0, to = 1.0, count = 3, "
                     "spacing = \"log\"}\nfrequency = 125.0\n", "sweep.amplitude_range with spacing"},
      {"negative", "vary = \"frequency\"\nfrequencies = [100.0, -5.0]\nstrain_amplitude = 0.001\n",
       "sweep.frequencies holds -5"},
      {"seeds twice", "vary = \"amplitude\"\namplitudes = [1.0]\nfrequency = 125.0\n"
                      "seeds = [1, 1]\n", "sweep.seeds holds 1 twice"},
      {"unknown", "vary = \"amplitude\"\namplitudes = [1.0]\nfrequency = 125.0\nseed = [1]\n",
       "sweep.seed is not a sweep key"},
      {"base override", "set = [\"particles.count = -3\"]\nvary = \"amplitude\"\n"
                        "amplitudes = [1.0]\nfrequency = 125.0\n", "particles.count"},
      // At 20 Hz small.toml's 2-period window (0.1 s) outlasts its 0.04 s of vibration.
      {"case config", "vary = \"frequency\"\nfrequencies = [125.0, 20.0]\n"
                      "strain_amplitude = 0.001\n", "vibration.window_periods"},
  };
  const ScratchDir dir;
  for (const BadSweep& c : cases) {
    SCOPED_TRACE(c.label);
    const CliResult r = run_cli(dir, {"sweep", write_sweep(dir, c.body), "--list"});
    EXPECT_EQ(r.code, 2) << r;
    EXPECT_TRUE(contains(r.err, c.expected)) << r;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << r;
  }
  const CliResult missing_base =
      run_cli(dir, {"sweep", dir.file("nowhere.toml"), "--list"});
  EXPECT_EQ(missing_base.code, 2) << missing_base;
}

// The whole sweep on this machine, two processes of one thread.
TEST(SweepEndToEnd, TwoSeedsThreeAmplitudesGiveRowsStatsAndStandaloneBits) {
  const ScratchDir dir;
  const std::string sweep = write_sweep(dir, kAmplitudeSweep);
  const std::string out = dir.file("out");
  const CliResult r = run_cli_bounded(
      dir, {"sweep", sweep, "--out", out, "--jobs", "2", "--threads", "1"}, 120.0);
  ASSERT_EQ(r.code, 0) << r;
  // A progress line with an ETA per finished case.
  int progress_lines = 0;
  for (const std::string& line : lines_of(r.out))
    progress_lines += line.rfind("[", 0) == 0 && contains(line, "ETA");
  EXPECT_EQ(progress_lines, 6) << r;

  const auto rows = read_csv(out + "/sweep.csv");
  ASSERT_EQ(rows.size(), 6u);
  const std::string amplitudes[] = {"0.3", "0.735", "1.2"};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(rows[k].at("case"), std::to_string(k));
    EXPECT_EQ(rows[k].at("seed"), k < 3 ? "1" : "2");
    EXPECT_EQ(rows[k].at("A_v"), amplitudes[k % 3]);
    EXPECT_EQ(number(rows[k].at("f_v")), 125.0);
    for (const char* key : {"phi_A_deg", "phi_B_deg", "delta_phi_deg", "eps_v_A", "eps_v_B",
                            "delta_eps_v", "wall_seconds", "A_d", "A_a"})
      EXPECT_TRUE(std::isfinite(number(rows[k].at(key)))) << key;
    EXPECT_NEAR(number(rows[k].at("delta_phi_deg")),
                number(rows[k].at("phi_B_deg")) - number(rows[k].at("phi_A_deg")), 1e-12);
    // Compaction and shear are the seed's: phi_A is the same for all its cases.
    EXPECT_EQ(rows[k].at("phi_A_deg"), rows[k - k % 3].at("phi_A_deg"));
  }
  EXPECT_NE(rows[0].at("phi_A_deg"), rows[3].at("phi_A_deg")) << "two seeds, two packings";
  // The field's variables: the contact strain at A is the seed's; the
  // vibration's dimensionless velocity grows as A_v (the same walls, the
  // same grains), and the strain amplitude over the contact strain is
  // the two columns' ratio.
  for (std::size_t k = 0; k < rows.size(); ++k) {
    SCOPED_TRACE(k);
    for (const char* key : {"granular_temperature_A", "granular_temperature_B", "contact_strain_A",
                            "strain_amplitude", "velocity_scaled", "acceleration_scaled",
                            "displacement_scaled", "strain_over_contact_strain"})
      EXPECT_GT(number(rows[k].at(key)), 0.0) << key;
    const std::size_t first = k - k % 3;
    EXPECT_EQ(rows[k].at("contact_strain_A"), rows[first].at("contact_strain_A"));
    EXPECT_NEAR(number(rows[k].at("velocity_scaled")) / number(rows[k].at("A_v")),
                number(rows[first].at("velocity_scaled")) / number(rows[first].at("A_v")),
                0.01 * number(rows[first].at("velocity_scaled")) / number(rows[first].at("A_v")));
    EXPECT_DOUBLE_EQ(number(rows[k].at("strain_over_contact_strain")),
                     number(rows[k].at("strain_amplitude")) / number(rows[k].at("contact_strain_A")));
  }
  // A stronger vibration takes more strength away (small.toml: -1.3, -3.8, -5.3 deg).
  EXPECT_LT(number(rows[2].at("delta_phi_deg")), number(rows[0].at("delta_phi_deg")));

  const auto stats = read_csv(out + "/sweep_stats.csv");
  ASSERT_EQ(stats.size(), 3u);
  for (std::size_t v = 0; v < 3; ++v) {
    SCOPED_TRACE(v);
    EXPECT_EQ(stats[v].at("A_v"), amplitudes[v]);
    EXPECT_EQ(stats[v].at("seeds"), "2");
    const double a = number(rows[v].at("delta_phi_deg")), b = number(rows[v + 3].at("delta_phi_deg"));
    EXPECT_NEAR(number(stats[v].at("delta_phi_deg_mean")), 0.5 * (a + b), 1e-12);
    EXPECT_NEAR(number(stats[v].at("delta_phi_deg_std")), std::abs(a - b) / std::sqrt(2.0), 1e-12);
  }
  EXPECT_EQ(dataset_length(out + "/sweep.h5", "cases/delta_phi_deg"), 6);
  EXPECT_EQ(dataset_length(out + "/sweep.h5", "cases/wall_seconds"), 6);
  EXPECT_EQ(dataset_length(out + "/sweep.h5", "stats/delta_phi_deg_std"), 3);

  // Case 5 against `vibrotriax run` of its config: the same bits.
  const std::string standalone = dir.file("standalone");
  const CliResult alone = run_cli(dir, {"run", kSmallConfig, "--out", standalone, "--quiet",
                                        "--threads", "1", "--set", "random.seed=2", "--set",
                                        "vibration.amplitude=1.2"});
  ASSERT_EQ(alone.code, 0) << alone;
  const Json expected = read_json(standalone + "/summary.json");
  const Json got = read_json(out + "/case-5/summary.json");
  for (const char* key : {"phi_A_deg", "phi_B_deg", "delta_phi_deg", "sigma_z_A", "sigma_z_B",
                          "eps_z_A", "eps_v_A", "eps_v_B", "delta_eps_v", "total_steps",
                          "compaction_stress_error", "lateral_stress_mean_final"})
    EXPECT_EQ(got.at(key).text, expected.at(key).text) << key;

  // Run again: every case is skipped, nothing is redone.
  const auto base_time = fs::last_write_time(out + "/seed-1/base/summary.json");
  const CliResult again = run_cli(dir, {"sweep", sweep, "--out", out, "--jobs", "2"});
  ASSERT_EQ(again.code, 0) << again;
  EXPECT_TRUE(contains(again.out, "6 already completed")) << again;
  EXPECT_EQ(fs::last_write_time(out + "/seed-1/base/summary.json"), base_time);

  // A lost case: collect names it and fails; its task alone brings it back.
  fs::remove_all(out + "/case-4");
  const CliResult collect = run_cli(dir, {"sweep-collect", out});
  EXPECT_NE(collect.code, 0) << collect;
  EXPECT_TRUE(contains(collect.err, "case 4 (seed 2")) << collect;
  EXPECT_FALSE(contains(collect.err, "case 3 ")) << collect;
  EXPECT_EQ(read_csv(out + "/sweep.csv").size(), 5u);
  const CliResult rerun = run_cli(dir, {"sweep", sweep, "--out", out, "--case", "4", "--quiet",
                                        "--threads", "1"});
  ASSERT_EQ(rerun.code, 0) << rerun;
  EXPECT_FALSE(contains(rerun.out, "making the base")) << rerun;
  EXPECT_EQ(fs::last_write_time(out + "/seed-1/base/summary.json"), base_time);
  const CliResult complete = run_cli(dir, {"sweep-collect", out});
  EXPECT_EQ(complete.code, 0) << complete;
  const auto collected = read_csv(out + "/sweep.csv");
  ASSERT_EQ(collected.size(), 6u);
  EXPECT_EQ(collected[4].at("delta_phi_deg"), rows[4].at("delta_phi_deg"));
}

// Array tasks of one seed started together: one makes the base, the others
// wait for its point A; each case is the one its index names.
TEST(SweepCase, ConcurrentTasksOfASeedShareOneBase) {
  const ScratchDir dir;
  const std::string sweep = write_sweep(dir, kAmplitudeSweep);
  const std::string out = dir.file("out");
  std::vector<std::unique_ptr<CliProcess>> tasks;
  for (const char* k : {"0", "1", "2"})
    tasks.push_back(std::make_unique<CliProcess>(
        dir, std::vector<std::string>{"sweep", sweep, "--out", out, "--case", k, "--quiet",
                                      "--threads", "1"}));
  int makers = 0;
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const CliResult r = tasks[k]->wait(120.0);
    ASSERT_EQ(r.code, 0) << r;
    makers += contains(r.out, "making the base run");
    const Json summary = read_json(out + "/case-" + std::to_string(k) + "/summary.json");
    EXPECT_EQ(summary.at("status").text, "completed");
  }
  EXPECT_EQ(makers, 1) << "exactly one task makes seed 1's compaction and shear";
  EXPECT_FALSE(fs::exists(out + "/seed-2")) << "no task of seed 2 ran";

  const CliResult collect = run_cli(dir, {"sweep-collect", out});
  EXPECT_EQ(collect.code, 1) << collect;
  for (const char* missing : {"case 3 (", "case 4 (", "case 5 ("})
    EXPECT_TRUE(contains(collect.err, missing)) << collect;
  EXPECT_EQ(read_csv(out + "/sweep.csv").size(), 3u);

  const CliResult out_of_range =
      run_cli(dir, {"sweep", sweep, "--out", out, "--case", "6", "--quiet"});
  EXPECT_EQ(out_of_range.code, 2) << out_of_range;
  EXPECT_TRUE(contains(out_of_range.err, "cases 0 to 5")) << out_of_range;
}

TEST(SweepCollect, ADirectoryThatIsNoSweepIsBadInput) {
  const ScratchDir dir;
  const CliResult r = run_cli(dir, {"sweep-collect", dir.file("nothing")});
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "not a sweep directory")) << r;
}

}  // namespace

// A friction x amplitude grid forks from the end of compaction (friction
// matters from there), yet its cases of one friction share the shear to A:
// one shear per friction, made once, every case vibrating from its own
// friction's point A and giving the summary of a standalone run.
TEST(SweepFork, AFrictionByAmplitudeGridShearsOncePerFriction) {
  const ScratchDir dir;
  const std::string sweep = write_sweep(
      dir, "grid = { \"particles.friction\" = [0.2, 0.3], \"vibration.amplitude\" = [0.3, 0.735] }\n"
           "seeds = [1]\n");
  const std::string out = dir.file("out");
  const CliResult r =
      run_cli_bounded(dir, {"sweep", sweep, "--out", out, "--jobs", "2", "--threads", "1"}, 300.0);
  ASSERT_EQ(r.code, 0) << r;
  int shears = 0, states = 0;
  for (const auto& entry : fs::directory_iterator(out + "/seed-1"))
    states += entry.is_directory() && entry.path().filename().string().rfind("point-A-", 0) == 0;
  for (int k = 0; k < 4; ++k)
    shears += contains(read_file(out + "/logs/case-" + std::to_string(k) + ".log"),
                       "making the shear to point A");
  EXPECT_EQ(states, 2) << "one point A per friction";
  EXPECT_EQ(shears, 2) << "each made once";
  const auto rows = read_csv(out + "/sweep.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].at("phi_A_deg"), rows[1].at("phi_A_deg"));
  EXPECT_EQ(rows[2].at("phi_A_deg"), rows[3].at("phi_A_deg"));
  EXPECT_NE(rows[0].at("phi_A_deg"), rows[2].at("phi_A_deg"));
  // Case 0 against `vibrotriax run` of its config: the same bits.
  const std::string standalone = dir.file("standalone");
  const CliResult alone = run_cli(dir, {"run", kSmallConfig, "--out", standalone, "--quiet",
                                        "--threads", "1", "--set", "particles.friction=0.2",
                                        "--set", "vibration.amplitude=0.3"});
  ASSERT_EQ(alone.code, 0) << alone;
  const Json expected = read_json(standalone + "/summary.json");
  const Json got = read_json(out + "/case-0/summary.json");
  for (const char* key : {"phi_A_deg", "phi_B_deg", "delta_phi_deg", "sigma_z_B", "eps_v_B",
                          "total_steps", "granular_temperature_B", "lateral_stress_mean_final"})
    EXPECT_EQ(got.at(key).text, expected.at(key).text) << key;
  // The figures draw each case with its shear: the shared run before it,
  // so that the case's curve is the standalone run's from the end of
  // compaction on.
  const std::string script =
      "import sys\n"
      "sys.path.insert(0, sys.argv[1])\n"
      "import numpy as np, plot_sweep\n"
      "from plot_common import Run\n"
      "sweep = plot_sweep.Sweep(sys.argv[2])\n"
      "runs, _ = plot_sweep.first_seed_runs(sweep)\n"
      "alone = Run(sys.argv[3]).series\n"
      "case = runs[0].series\n"
      "tail = alone['t'] >= case['t'][0]\n"
      "print('shear rows', int((case['phase'] == 2).sum()) > 10)\n"
      "print('same curve', np.array_equal(np.unique(case['sigma_z']), np.unique(alone['sigma_z'][tail])))\n";
  const std::string printed = vt_test::run_python(
      dir.path(), script, {std::string(VT_SOURCE_DIR) + "/scripts", out, standalone});
  EXPECT_TRUE(contains(printed, "shear rows True")) << printed;
  EXPECT_TRUE(contains(printed, "same curve True")) << printed;
}
