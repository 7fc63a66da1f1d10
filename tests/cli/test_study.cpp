// `vibrotriax study` end to end on configs/small.toml: two sweeps that make
// the same base share it (one run per seed, linked), the reference pair is
// found, every case is collected, and the report holds the table and
// figures that exist; a rerun does nothing; a bad study file exits 2.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace {

using namespace vt_cli_test;

void write_study(const ScratchDir& dir, const std::string& extra = "") {
  write_file(dir.file("amplitude.toml"),
             "[sweep]\nbase = \"" + kSmallConfig +
                 "\"\nvary = \"amplitude\"\namplitudes = [0.735, 1.47]\nfrequency = 125.0\n");
  write_file(dir.file("axis.toml"),
             "[sweep]\nbase = \"" + kSmallConfig + "\"\ngrid = { \"vibration.axis\" = [\"x\", \"y\"] }\n");
  write_file(dir.file("study.toml"),
             "[study]\ntitle = \"A small study\"\nseeds = [1, 2]\nreference = \"amplitude\"\n" + extra +
                 "sweeps = [ { name = \"amplitude\", file = \"amplitude.toml\", title = \"A_v\" },\n"
                 "           { name = \"axis\", file = \"axis.toml\", title = \"the axis\" } ]\n");
}

TEST(Study, TwoSweepsShareTheirBasesAndEndInAReport) {
  const ScratchDir dir;
  write_study(dir);
  const std::string out = dir.file("out");
  const CliResult r = run_cli_bounded(dir, {"study", dir.file("study.toml"), "--out", out,
                                            "--jobs", "2"}, 600.0);
  ASSERT_EQ(r.code, 0) << r;
  // One progress line with the ETA of the whole study per case.
  int progress = 0;
  for (const std::string& line : lines_of(r.out))
    progress += line.rfind("[", 0) == 0 && contains(line, "ETA");
  EXPECT_EQ(progress, 8) << r;
  // The axis sweep's bases are the amplitude sweep's: made once per seed.
  for (const char* seed : {"seed-1", "seed-2"}) {
    EXPECT_TRUE(fs::is_symlink(out + "/axis/" + seed)) << seed;
    EXPECT_TRUE(fs::exists(out + "/amplitude/" + seed + "/base/summary.json")) << seed;
  }
  int makers = 0;
  for (const auto& entry : fs::recursive_directory_iterator(out))
    if (entry.path().extension() == ".log") makers += contains(read_file(entry.path()), "making the base run");
  EXPECT_EQ(makers, 2) << "one base per seed for both sweeps";
  // Every case of each sweep collected, the study described.
  for (const char* sweep : {"amplitude", "axis"})
    EXPECT_EQ(lines_of(read_file(out + "/" + sweep + "/sweep.csv")).size(), 5u) << sweep;
  const Json study = read_json(out + "/study.json");
  EXPECT_EQ(study.at("reference").at("vibrated").text, "amplitude/case-0");
  EXPECT_EQ(study.at("reference").at("novib").text, "amplitude/seed-1/base");
  EXPECT_EQ(study.at("sweeps").values.size(), 2u);
  // The report: a table per sweep with its seed spread, figures inline that exist.
  const std::string report = read_file(out + "/report.md");
  EXPECT_TRUE(contains(report, "# A small study")) << report;
  EXPECT_TRUE(contains(report, "| vibration.axis")) << report;
  EXPECT_TRUE(contains(report, "mean ± std")) << report;
  int figures = 0;
  for (const std::string& line : lines_of(report)) {
    const auto open = line.find("](figures/");
    if (line.rfind("![", 0) != 0 || open == std::string::npos) continue;
    const std::string figure = line.substr(open + 2, line.find(')', open) - open - 2);
    EXPECT_TRUE(fs::exists(out + "/" + figure)) << figure;
    ++figures;
  }
  EXPECT_GE(figures, 8) << report;
  EXPECT_TRUE(fs::exists(out + "/figures/axis_sweep_vs_vibration_axis.png"));
  // Each base's first axial mode, measured once (the axis sweep's bases are
  // links to the amplitude sweep's), is the f_1 of its seed's cases.
  for (const char* seed : {"seed-1", "seed-2"}) {
    const std::string modes = out + "/amplitude/" + seed + "/base/modes-point-A/modes.json";
    ASSERT_TRUE(fs::exists(modes)) << modes;
    EXPECT_GT(read_json(modes).at("first_mode_hz").number(), 0.0);
  }
  const std::vector<std::string> rows = lines_of(read_file(out + "/amplitude/sweep.csv"));
  EXPECT_TRUE(contains(rows[0], "first_mode") && contains(rows[0], "frequency_over_f1")) << rows[0];
  EXPECT_TRUE(contains(report, "## What controls the weakening")) << report;
  EXPECT_TRUE(fs::exists(out + "/figures/collapse.png"));

  // Again: nothing to run, the same report.
  const CliResult again = run_cli_bounded(dir, {"study", dir.file("study.toml"), "--out", out}, 300.0);
  ASSERT_EQ(again.code, 0) << again;
  EXPECT_TRUE(contains(again.out, "0 run, 8 already completed")) << again;
}

TEST(Study, ABadStudyFileExitsTwoNamingTheLine) {
  const ScratchDir dir;
  write_study(dir, "seeds_ = [3]\n");
  CliResult r = run_cli(dir, {"study", dir.file("study.toml"), "--out", dir.file("out")});
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "study.toml:5: study.seeds_ is not a study key")) << r;
  write_file(dir.file("study.toml"),
             "[study]\nsweeps = [ { name = \"a\", file = \"missing.toml\" } ]\n");
  r = run_cli(dir, {"study", dir.file("study.toml"), "--out", dir.file("out")});
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "study.toml:2: study.sweeps.file = \"missing.toml\"")) << r;
  write_study(dir, "set = [\"particles.frictoin = 0.2\"]\n");
  r = run_cli(dir, {"study", dir.file("study.toml"), "--out", dir.file("out")});
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "unknown key 'particles.frictoin'")) << r;
  EXPECT_FALSE(fs::exists(dir.file("out") + "/amplitude/case-0")) << "nothing ran";
}

}  // namespace
