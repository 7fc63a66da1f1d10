// Test programs run through the command line: the reference written as a
// [[stage]] list runs bit for bit as the default, a rest holds the axial
// strain, a shear resumed after a vibration reports the strain it took to
// recover sigma_z at A (checked against the series), two vibrations each
// get their periods and their point B, and a fork from point A takes the
// keys of the stages still to come. Outputs are read with the HDF5 C
// library and the suite's JSON reader.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "h5_contents.hpp"

namespace {

using namespace vt_cli_test;

// The small config's sections with the stages of `program`, run on one thread.
CliResult run_program(const ScratchDir& dir, const std::string& name, const std::string& program,
                      const std::vector<std::string>& extra = {}) {
  const std::string config =
      dir.write(name + ".toml", read_file(kSmallConfig) + program).string();
  std::vector<std::string> args{"run", config, "--out", dir.file(name), "--threads", "1", "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return run_cli(dir, args);
}

const std::string kStage = "\n[[stage]]\nkind = ";

// A sweep of `key` over `values` (TOML) on the small config's sections
// with `program`'s stages, one seed: `sweep --list` says it forks from
// `fork`, the sweep runs, and so does the program whole with case 1's
// `value`. Their summaries, for the test to compare.
struct SweptProgram {
  Json whole, case_1;
};
SweptProgram sweep_program(const ScratchDir& dir, const std::string& program,
                           const std::string& key, const std::string& values,
                           const std::string& value, const std::string& fork) {
  dir.write("program.toml", read_file(kSmallConfig) + program);
  const std::string sweep =
      dir.write("sweep.toml", "[sweep]\nbase = \"program.toml\"\ngrid = { \"" + key +
                                  "\" = " + values + " }\n")
          .string();
  const CliResult listed = run_cli(dir, {"sweep", sweep, "--list"});
  EXPECT_EQ(listed.code, 0) << listed;
  EXPECT_TRUE(contains(listed.out, "forked from " + fork)) << listed;
  const CliResult swept = run_cli(dir, {"sweep", sweep, "--out", dir.file("sweep"), "--jobs", "1",
                                        "--threads", "1", "--quiet"});
  EXPECT_EQ(swept.code, 0) << swept;
  const CliResult whole = run_program(dir, "whole", program, {"--set", key + "=" + value});
  EXPECT_EQ(whole.code, 0) << whole;
  return {read_json(dir.file("whole") + "/summary.json"),
          read_json(dir.file("sweep") + "/case-1/summary.json")};
}

TEST(ProgramRun, TheReferenceWrittenAsAListRunsBitwiseAsTheDefault) {
  const ScratchDir dir;
  const CliResult listed = run_program(dir, "listed", kStage + "\"compaction\"\n" + kStage +
                                                          "\"shear\"\n" + kStage + "\"vibration\"\n");
  ASSERT_EQ(listed.code, 0) << listed;
  const CliResult reference = run_cli(
      dir, {"run", kSmallConfig, "--out", dir.file("reference"), "--threads", "1", "--quiet"});
  ASSERT_EQ(reference.code, 0) << reference;
  const H5Contents a = read_h5_contents(dir.file("reference") + "/results.h5");
  const H5Contents b = read_h5_contents(dir.file("listed") + "/results.h5");
  ASSERT_GT(a.bytes.size(), 50u);
  EXPECT_EQ(a.shapes, b.shapes);
  for (const auto& [name, bytes] : a.bytes) EXPECT_TRUE(b.bytes.at(name) == bytes) << name;
  const Json ja = read_json(dir.file("reference") + "/summary.json");
  const Json jb = read_json(dir.file("listed") + "/summary.json");
  for (const char* key : {"phi_A_deg", "phi_B_deg", "delta_phi_deg", "sigma_z_B", "eps_v_B",
                          "permanent_axial_strain", "total_steps", "mechanical_coordination_number_B",
                          "granular_temperature_B"})
    EXPECT_EQ(ja.at(key).text, jb.at(key).text) << key;
  // The list's summary names its stages and their points; the reference's has none.
  EXPECT_FALSE(ja.has("program"));
  ASSERT_TRUE(jb.has("program"));
  EXPECT_EQ(jb.at("program").values.size(), 3u);
  EXPECT_EQ(jb.at("stages").at("vibration").at("sigma_z_B").text, ja.at("sigma_z_B").text);
}

TEST(ProgramRun, ARestHoldsTheAxialStrainWithTheLateralServoOn) {
  const ScratchDir dir;
  const CliResult r = run_program(dir, "rest", kStage + "\"compaction\"\n" + kStage + "\"shear\"\n" +
                                                   kStage + "\"rest\"\nduration = 0.03\n");
  ASSERT_EQ(r.code, 0) << r;
  const SeriesData series = read_series(dir.file("rest") + "/results.h5");
  const auto& stage = series.columns.at("phase");
  const auto& eps_z = series.columns.at("eps_z");
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < stage.size(); ++k)
    if (stage[k] == 4.0) rows.push_back(k);
  ASSERT_GT(rows.size(), 10u);
  // The z walls do not move: the strain of every row is the shear's last, bit for bit.
  for (const std::size_t k : rows) EXPECT_EQ(eps_z[k], eps_z[rows.front() - 1]) << k;
  // The lateral pairs keep P while the packing creeps under them.
  const double pressure = 40e3;
  for (const char* axis : {"sigma_x", "sigma_y"}) {
    double mean = 0.0;
    for (const std::size_t k : rows) mean += series.columns.at(axis)[k] / static_cast<double>(rows.size());
    EXPECT_NEAR(mean, pressure, 0.02 * pressure) << axis;
  }
  const Json j = read_json(dir.file("rest") + "/summary.json");
  EXPECT_NEAR(j.at("stages").at("rest").at("sim_seconds").number(), 0.03, 1e-4);
  // The phase column says what its 4 means.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen((dir.file("rest") + "/results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t phase = H5Dopen2(file, "series/phase", H5P_DEFAULT);
  ASSERT_GE(phase, 0);
  EXPECT_EQ(read_string_attribute(phase, "description").value_or(""),
            "1 compaction, 2 shear, 3 vibration, 4 rest");
  H5Dclose(phase);
  H5Fclose(file);
  // No vibration, no point B: null, not a made-up angle.
  EXPECT_EQ(j.at("phi_B_deg").kind, Json::Kind::Null);
  EXPECT_EQ(j.at("delta_phi_deg").kind, Json::Kind::Null);
  EXPECT_TRUE(fs::exists(dir.file("rest") + "/checkpoints/point-A.h5"));
  EXPECT_TRUE(fs::exists(dir.file("rest") + "/checkpoints/final.h5"));
}

// The strain a resumed shear takes to bring sigma_z back to A's, against
// the series: it lies between the strains of the samples either side of
// the first one at or above sigma_z at A (the protocol checks each step,
// the series holds every sample_every-th).
TEST(ProgramRun, AShearResumedAfterTheVibrationRecordsTheStrainToRecoverA) {
  const ScratchDir dir;
  const CliResult r = run_program(
      dir, "recovery",
      kStage + "\"compaction\"\n" + kStage + "\"shear\"\n" + kStage +
          "\"vibration\"\nperiods = 5\namplitude = 1.5\n" + kStage +
          "\"shear\"\naxial_strain = 0.008\n" + kStage + "\"shear\"\naxial_strain = 0.009\n",
      {"--set", "output.sample_every=20"});
  ASSERT_EQ(r.code, 0) << r;
  const Json j = read_json(dir.file("recovery") + "/summary.json");
  const Json& resumed = j.at("stages").at("shear 2");
  ASSERT_TRUE(resumed.has("recovery_strain")) << "no recovery recorded";
  ASSERT_EQ(resumed.at("recovery_strain").kind, Json::Kind::Number) << "sigma_z never got back to A's";
  const double recovery = resumed.at("recovery_strain").number();
  const double sigma_a = j.at("sigma_z_A").number();
  // The vibration weakened the sample: sigma_z fell below A's.
  EXPECT_LT(j.at("stages").at("vibration").at("sigma_z_end").number(), sigma_a);
  EXPECT_GT(recovery, 0.0);
  const SeriesData series = read_series(dir.file("recovery") + "/results.h5");
  const auto& t = series.columns.at("t");
  const auto& sigma = series.columns.at("sigma_z");
  const auto& eps_z = series.columns.at("eps_z");
  const double shear_2_start = j.at("stages").at("compaction").at("sim_seconds").number() +
                               j.at("stages").at("shear").at("sim_seconds").number() +
                               j.at("stages").at("vibration").at("sim_seconds").number();
  const double from = j.at("stages").at("vibration").at("eps_z_end").number();
  std::size_t first = 0;
  for (std::size_t k = 0; k < t.size() && first == 0; ++k)
    if (t[k] > shear_2_start + 1e-12 && sigma[k] >= sigma_a) first = k;
  ASSERT_GT(first, 0u);
  EXPECT_LE(recovery, from - eps_z[first] + 1e-15);
  EXPECT_GE(recovery, from - eps_z[first - 1] - 1e-15);
  EXPECT_EQ(j.at("program").values.size(), 5u);
  EXPECT_EQ(j.at("program").values[3].text, "shear 2");
  // A shear after a shear recovers nothing: no vibration lies between them.
  EXPECT_FALSE(j.at("stages").at("shear 3").has("recovery_strain"));
}

TEST(ProgramRun, TwoVibrationsEachGetTheirOwnPeriodsAndPointB) {
  const ScratchDir dir;
  const CliResult r = run_program(dir, "memory",
                                  kStage + "\"compaction\"\n" + kStage + "\"shear\"\n" + kStage +
                                      "\"vibration\"\nperiods = 4\namplitude = 0.3\n" + kStage +
                                      "\"vibration\"\nperiods = 6\namplitude = 1.2\n"
                                      "frequency = 500.0\n");
  ASSERT_EQ(r.code, 0) << r;
  const SeriesData periods = read_series(dir.file("memory") + "/results.h5", "periods");
  EXPECT_EQ(periods.columns.at("period").size(), 4u + 6u);
  const Json j = read_json(dir.file("memory") + "/summary.json");
  const Json& first = j.at("stages").at("vibration");
  const Json& second = j.at("stages").at("vibration 2");
  ASSERT_TRUE(first.has("sigma_z_B") && second.has("sigma_z_B"));
  EXPECT_NE(first.at("sigma_z_B").text, second.at("sigma_z_B").text);
  // The run's B and its vibration's variables are the last vibration's.
  EXPECT_EQ(j.at("sigma_z_B").text, second.at("sigma_z_B").text);
  EXPECT_NEAR(j.at("vibration_variables").at("strain_amplitude").number(),
              1.2 / (2.0 * std::numbers::pi * 500.0), 1e-15);
  EXPECT_NEAR(j.at("vibration_variables").at("cycles").number(), 6.0, 1e-9);
  // The faster vibration is sampled 20 times a period, as the sections' is.
  const SeriesData series = read_series(dir.file("memory") + "/results.h5");
  const double second_start = j.at("stages").at("compaction").at("sim_seconds").number() +
                              j.at("stages").at("shear").at("sim_seconds").number() +
                              first.at("sim_seconds").number();
  std::size_t rows = 0;
  for (const double t : series.columns.at("t")) rows += t > second_start + 1e-12 ? 1 : 0;
  EXPECT_GE(rows, 6u * 19u);
}

TEST(ProgramRun, AForkFromPointATakesTheKeysOfTheStagesToCome) {
  const ScratchDir dir;
  const std::string program = kStage + "\"compaction\"\n" + kStage + "\"shear\"\n" + kStage +
                              "\"vibration\"\nperiods = 3\n" + kStage +
                              "\"shear\"\naxial_strain = 0.004\n";
  const CliResult whole = run_program(dir, "whole", program, {"--set", "stage.3.amplitude=1.1"});
  ASSERT_EQ(whole.code, 0) << whole;
  const CliResult base = run_program(dir, "base", program);
  ASSERT_EQ(base.code, 0) << base;
  const std::string config = dir.file("base.toml");
  const CliResult fork =
      run_cli(dir, {"run", config, "--from-checkpoint", dir.file("base") + "/checkpoints/point-A.h5",
                    "--set", "stage.3.amplitude=1.1", "--out", dir.file("fork"), "--threads", "1",
                    "--quiet"});
  ASSERT_EQ(fork.code, 0) << fork;
  const Json a = read_json(dir.file("whole") + "/summary.json");
  const Json b = read_json(dir.file("fork") + "/summary.json");
  for (const char* key : {"phi_A_deg", "phi_B_deg", "sigma_z_B", "total_steps"})
    EXPECT_EQ(a.at(key).text, b.at(key).text) << key;
  EXPECT_EQ(a.at("stages").at("shear 2").at("sigma_z_end").text,
            b.at("stages").at("shear 2").at("sigma_z_end").text);
  // The shear to A is behind the state: its target cannot change.
  const CliResult refused =
      run_cli(dir, {"run", config, "--from-checkpoint", dir.file("base") + "/checkpoints/point-A.h5",
                    "--set", "stage.2.axial_strain=0.003", "--out", dir.file("refused"), "--quiet"});
  EXPECT_EQ(refused.code, 2) << refused;
  EXPECT_TRUE(contains(refused.err, "stage.2.axial_strain")) << refused;
  // `modes` pulses the state at A: the program up to it, then the pulse.
  const CliResult modes = run_cli(dir, {"modes", dir.file("base"), "--at", "point-A", "--out",
                                        dir.file("modes"), "--threads", "1", "--quiet"});
  EXPECT_TRUE(modes.code == 0 || modes.code == 1) << modes;  // 1: a response that does not ring
  EXPECT_TRUE(fs::exists(dir.file("modes") + "/modes.json")) << modes;
  const Json pulsed = read_json(dir.file("modes") + "/summary.json");
  ASSERT_TRUE(pulsed.has("program"));
  ASSERT_EQ(pulsed.at("program").values.size(), 3u);
  EXPECT_EQ(pulsed.at("program").values[2].text, "vibration");
  EXPECT_EQ(pulsed.at("phi_A_deg").text, b.at("phi_A_deg").text);
}

// A sweep of a vibration still to come forks from each seed's point A
// (its base runs the program and stops there); a case equals the program
// run whole with its key.
TEST(ProgramRun, ASweepOfALaterStageForksFromPointA) {
  const ScratchDir dir;
  const std::string program = kStage + "\"compaction\"\n" + kStage + "\"shear\"\n" + kStage +
                              "\"vibration\"\nperiods = 3\n" + kStage +
                              "\"shear\"\naxial_strain = 0.004\n";
  const auto [a, b] = sweep_program(dir, program, "stage.3.amplitude", "[0.5, 1.1]", "1.1", "point A");
  ASSERT_FALSE(HasFailure());
  for (const char* key : {"phi_A_deg", "phi_B_deg", "delta_phi_deg", "total_steps"})
    EXPECT_EQ(a.at(key).text, b.at(key).text) << key;
  EXPECT_EQ(a.at("stages").at("shear 2").at("sigma_z_end").text,
            b.at("stages").at("shear 2").at("sigma_z_end").text);
  // The stage key's column is a number, as the key it sets.
  const SeriesData table = read_series(dir.file("sweep") + "/sweep.h5", "cases");
  EXPECT_EQ(table.columns.at("stage.3.amplitude"), (std::vector<double>{0.5, 1.1}));
  EXPECT_EQ(table.units.at("stage.3.amplitude"), "1/s");
  // sweep.csv holds each stage's results beside the run's: the vibration's
  // phi_B and the resumed shear's recovery strain, as the summary has them.
  const auto rows = read_csv(dir.file("sweep") + "/sweep.csv");
  ASSERT_EQ(rows.size(), 2u);
  const auto& case_1 = rows[1];
  ASSERT_TRUE(case_1.count("vibration_phi_B_deg") && case_1.count("shear_2_recovery_strain"));
  EXPECT_DOUBLE_EQ(std::stod(case_1.at("vibration_phi_B_deg")),
                   b.at("stages").at("vibration").at("phi_B_deg").number());
  const Json& recovery = b.at("stages").at("shear 2").at("recovery_strain");
  const std::string recovered = case_1.at("shear_2_recovery_strain");
  if (recovery.kind == Json::Kind::Number)
    EXPECT_DOUBLE_EQ(std::stod(recovered), recovery.number());
  else
    EXPECT_EQ(recovered, "nan");
}

// A sweep of the last stage's keys forks past A, from the end of the
// stage before it: each seed's base runs the program to there and stops.
TEST(ProgramRun, ASweepOfTheLastStageForksFromTheEndOfTheStageBeforeIt) {
  const ScratchDir dir;
  const std::string program = kStage + "\"compaction\"\n" + kStage + "\"shear\"\n" + kStage +
                              "\"vibration\"\nperiods = 3\n" + kStage +
                              "\"rest\"\nduration = 0.01\n" + kStage +
                              "\"vibration\"\nperiods = 3\n";
  const auto [a, b] =
      sweep_program(dir, program, "stage.5.amplitude", "[0.4, 1.2]", "1.2", "the end of rest");
  ASSERT_FALSE(HasFailure());
  const std::string base = dir.file("sweep") + "/seed-1/base";
  EXPECT_TRUE(fs::exists(base + "/checkpoints/end-rest.h5"));
  EXPECT_FALSE(fs::exists(base + "/checkpoints/final.h5")) << "the base ran past its fork";
  EXPECT_EQ(read_json(base + "/summary.json").at("stopped_at").text, "the end of rest");
  for (const char* key : {"phi_A_deg", "phi_B_deg", "sigma_z_B", "total_steps"})
    EXPECT_EQ(a.at(key).text, b.at(key).text) << key;
  EXPECT_EQ(a.at("stages").at("vibration").at("sigma_z_B").text,
            b.at("stages").at("vibration").at("sigma_z_B").text);
  // The cases share the base's point A, so its first axial mode (as
  // `study` measures it) is their f_1.
  const CliResult modes = run_cli(dir, {"modes", base, "--threads", "1"});
  ASSERT_EQ(modes.code, 0) << modes;
  const double f1 = read_json(base + "/modes-point-A/modes.json").at("first_mode_hz").number();
  ASSERT_GT(f1, 0.0);
  const CliResult collect = run_cli(dir, {"sweep-collect", dir.file("sweep")});
  ASSERT_EQ(collect.code, 0) << collect;
  for (const auto& row : read_csv(dir.file("sweep") + "/sweep.csv"))
    EXPECT_NEAR(std::stod(row.at("first_mode")), f1, 1e-9 * f1) << row.at("case");
}

}  // namespace
