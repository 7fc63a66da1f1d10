// The command line, end to end: the real `vibrotriax` binary is run through
// the shell with stdout and stderr captured to files, and its outputs are
// read back with the HDF5 C library, a small JSON reader of our own and (when
// available) Python's h5py, not with the project's own readers. The helpers
// shared with test_checkpoint_cli.cpp are in cli_test_support.hpp.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include "cli_test_support.hpp"
#include "config/config.hpp"

namespace {

using namespace vt_cli_test;
using vt_test::python_has;
using vt_test::run_python;

// ---------------------------------------------------------------------------
// The series of results.h5.

// The columns the series must hold, with their units.
const std::vector<std::pair<std::string, std::string>> kSeriesUnits = {
    {"t", "s"},          {"step", "1"},         {"phase", "1"},
    {"sigma_x", "Pa"},   {"sigma_y", "Pa"},     {"sigma_z", "Pa"},
    {"eps_x", "1"},      {"eps_y", "1"},        {"eps_z", "1"},
    {"eps_v", "1"},      {"q", "Pa"},           {"p", "Pa"},
    {"phi", "deg"},      {"unbalanced_force", "1"}, {"coordination_number", "1"},
    {"porosity", "1"},   {"kinetic_energy", "J"},   {"wall_x_low", "m"},
    {"wall_x_high", "m"}, {"wall_y_low", "m"},   {"wall_y_high", "m"},
    {"wall_z_low", "m"}, {"wall_z_high", "m"},
};

// All datasets one-dimensional, of one length; returns that length.
std::size_t check_series_shape(const SeriesData& series) {
  std::size_t length = 0;
  bool first = true;
  for (const auto& [name, values] : series.columns) {
    EXPECT_TRUE(series.one_dimensional.at(name)) << name;
    if (first) length = values.size();
    first = false;
    EXPECT_EQ(values.size(), length) << "series/" << name << " differs in length";
  }
  return length;
}

// ---------------------------------------------------------------------------
// End to end on configs/small.toml: one run shared by the tests of the suite.

class CliSmallRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir("small_run");
    out_ = dir_->file("out");
    result_ = new CliResult(
        run_cli(*dir_, {"run", kSmallConfig, "--out", out_, "--quiet", "--threads", "1"}));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
    result_ = nullptr;
    dir_ = nullptr;
  }
  void SetUp() override {
    ASSERT_EQ(result_->code, 0) << *result_;
    ASSERT_TRUE(fs::exists(out_ + "/results.h5"));
    ASSERT_TRUE(fs::exists(out_ + "/summary.json"));
  }
  static ScratchDir* dir_;
  static std::string out_;
  static CliResult* result_;
};

ScratchDir* CliSmallRun::dir_ = nullptr;
std::string CliSmallRun::out_;
CliResult* CliSmallRun::result_ = nullptr;

TEST_F(CliSmallRun, ExitsZeroAndWritesBothFiles) {
  EXPECT_EQ(result_->code, 0);
  EXPECT_TRUE(contains(result_->out, "results.h5")) << *result_;
  EXPECT_EQ(result_->err, "") << "a successful --quiet run prints nothing on stderr";
}

TEST_F(CliSmallRun, SummaryHasTheRequiredFinitePositiveFields) {
  const Json summary = read_json(out_ + "/summary.json");
  ASSERT_EQ(summary.kind, Json::Kind::Object);
  ASSERT_TRUE(summary.has("status"));
  EXPECT_EQ(summary.at("status").text, "completed");
  for (const char* key : {"phi_A_deg", "phi_B_deg", "delta_phi_deg", "sigma_z_A", "sigma_z_B",
                          "eps_v_A", "eps_v_B", "compaction_stress_error",
                          "compaction_unbalanced_force", "dt"}) {
    SCOPED_TRACE(key);
    ASSERT_TRUE(summary.has(key));
    ASSERT_EQ(summary.at(key).kind, Json::Kind::Number);
    EXPECT_TRUE(std::isfinite(summary.at(key).number())) << summary.at(key).text;
  }
  ASSERT_TRUE(summary.has("stages"));
  const Json& stages = summary.at("stages");
  ASSERT_EQ(stages.keys, (std::vector<std::string>{"compaction", "shear", "vibration"}));
  for (std::size_t i = 0; i < stages.keys.size(); ++i) {
    SCOPED_TRACE(stages.keys[i]);
    const Json& stage = stages.values[i];
    ASSERT_TRUE(stage.has("steps"));
    ASSERT_TRUE(stage.has("wall_seconds"));
    EXPECT_GT(stage.at("steps").number(), 0.0);
    EXPECT_GE(stage.at("wall_seconds").number(), 0.0);
    EXPECT_TRUE(std::isfinite(stage.at("wall_seconds").number()));
  }

  // Internal consistency: the angles follow from the stresses (docs/model.md section 6) and
  // delta_phi is their difference; the shear compresses the sample.
  const double pressure = 40e3;
  auto angle = [&](double sigma_z) {
    return std::asin((sigma_z - pressure) / (sigma_z + pressure)) * 180.0 / std::numbers::pi;
  };
  const double phi_a = summary.at("phi_A_deg").number();
  const double phi_b = summary.at("phi_B_deg").number();
  EXPECT_NEAR(phi_a, angle(summary.at("sigma_z_A").number()), 1e-9);
  EXPECT_NEAR(phi_b, angle(summary.at("sigma_z_B").number()), 1e-9);
  EXPECT_NEAR(summary.at("delta_phi_deg").number(), phi_b - phi_a, 1e-9);
  EXPECT_GT(summary.at("sigma_z_A").number(), pressure);
  EXPECT_GT(phi_a, 0.0);
  if (summary.has("eps_z_A")) {
    EXPECT_NEAR(summary.at("eps_z_A").number(), -0.002, 1e-5);
  }
}

TEST_F(CliSmallRun, CompactionMetTheTolerances) {
  const Json summary = read_json(out_ + "/summary.json");
  const double stress_error = summary.at("compaction_stress_error").number();
  const double unbalanced = summary.at("compaction_unbalanced_force").number();
  EXPECT_GE(stress_error, 0.0);
  EXPECT_LT(stress_error, 1e-3);
  EXPECT_GE(unbalanced, 0.0);
  EXPECT_LT(unbalanced, 0.01);
}

TEST_F(CliSmallRun, SeriesIsCompleteAndConsistent) {
  const SeriesData series = read_series(out_ + "/results.h5");
  for (const auto& [name, unit] : kSeriesUnits) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(series.columns.count(name)) << "series/" << name << " is missing";
    ASSERT_TRUE(series.units.count(name)) << "series/" << name << " has no unit attribute";
    EXPECT_EQ(series.units.at(name), unit);
  }
  for (const auto& [name, values] : series.columns)
    EXPECT_TRUE(series.units.count(name)) << "series/" << name << " has no unit attribute";
  const std::size_t n = check_series_shape(series);
  ASSERT_GT(n, 10u);

  const Json summary = read_json(out_ + "/summary.json");
  const double dt = summary.at("dt").number();
  const auto& t = series.columns.at("t");
  const auto& step = series.columns.at("step");
  const auto& phase = series.columns.at("phase");
  for (std::size_t i = 0; i < n; ++i) {
    SCOPED_TRACE("row " + std::to_string(i));
    if (i > 0) {
      ASSERT_GT(step[i], step[i - 1]) << "step must increase strictly";
      ASSERT_GE(phase[i], phase[i - 1]) << "phase must not decrease";
    }
    ASSERT_NEAR(t[i], step[i] * dt, 1e-12 * std::abs(step[i] * dt));
    ASSERT_TRUE(phase[i] == 1.0 || phase[i] == 2.0 || phase[i] == 3.0) << "phase " << phase[i];
  }
  EXPECT_EQ(phase.front(), 1.0);
  EXPECT_NE(std::find(phase.begin(), phase.end(), 2.0), phase.end());
  EXPECT_NE(std::find(phase.begin(), phase.end(), 3.0), phase.end());
  // Everything is finite, except where undefined: phi for a tensile sigma_z
  // (wall dashpots early in compaction), the unbalanced force (+inf)
  // while the cloud has no contact at all, and the inertial number (NaN)
  // while the mean stress is not a compression.
  const std::vector<double>& sigma_z = series.columns.at("sigma_z");
  const std::vector<double>& mean_stress = series.columns.at("p");
  const std::vector<double>& coordination = series.columns.at("coordination_number");
  for (const auto& [name, values] : series.columns)
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (name == "phi" && sigma_z[i] < 0.0) continue;
      if (name == "inertial_number" && mean_stress[i] <= 0.0 && std::isnan(values[i])) continue;
      if (name == "unbalanced_force" && coordination[i] == 0.0 && values[i] == INFINITY) continue;
      ASSERT_TRUE(std::isfinite(values[i])) << "series/" << name << " row " << i;
    }

  // The root attribute holds the resolved config, which reads back.
  ASSERT_TRUE(series.config.has_value());
  const vt::Config stored = vt::parse_config(*series.config, "results.h5:config");
  EXPECT_EQ(stored, vt::load_config(kSmallConfig));
}

TEST_F(CliSmallRun, SeriesReadsWithPlainH5py) {
  ASSERT_TRUE(python_has("h5py, numpy")) << "no h5py for /usr/bin/python3 (scripts/install-deps.sh)";
  const std::string script =
      "import h5py\n"
      "f = h5py.File(" + std::string("'") + out_ + "/results.h5', 'r')\n"
      "phi = f['series']['phi'][:]\n"
      "n = {len(f['series'][k][:]) for k in f['series']}\n"
      "print(len(phi), len(n), f['series']['sigma_z'].attrs['unit'])\n";
  const std::string output = run_python(dir_->path(), script);
  const SeriesData series = read_series(out_ + "/results.h5");
  const std::string expected = std::to_string(series.columns.at("phi").size()) + " 1 Pa\n";
  EXPECT_EQ(output, expected);
}

// ---------------------------------------------------------------------------
// Other runs of the small config. Runs whose thread count does not matter use
// --threads 1: OpenMP threads that spin-wait slow down badly on a busy machine.

TEST(CliRun, WithoutVibrationShearContinuesPastA) {
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(
      dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--set",
            "vibration.enabled=false"});
  ASSERT_EQ(r.code, 0) << r;
  const Json summary = read_json(out + "/summary.json");
  EXPECT_EQ(summary.at("status").text, "completed");
  const Json& stages = summary.at("stages");
  EXPECT_FALSE(stages.has("vibration"));
  ASSERT_EQ(stages.keys.size(), 3u);
  EXPECT_EQ(stages.keys[0], "compaction");
  EXPECT_EQ(stages.keys[1], "shear");
  EXPECT_TRUE(contains(stages.keys[2], "shear") && contains(stages.keys[2], "A"))
      << "final stage '" << stages.keys[2] << "'";
  EXPECT_GT(stages.values[2].at("steps").number(), 0.0);
  EXPECT_TRUE(std::isfinite(summary.at("phi_B_deg").number()));

  const SeriesData series = read_series(out + "/results.h5");
  ASSERT_GT(check_series_shape(series), 10u);
  for (double phase : series.columns.at("phase")) ASSERT_NE(phase, 3.0);
}

TEST(CliRun, RefusesToOverwriteWithoutForce) {
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult first =
      run_cli(dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1"});
  ASSERT_EQ(first.code, 0) << first;
  const std::string summary_before = read_file(out + "/summary.json");

  const CliResult again = run_cli(dir, {"run", kSmallConfig, "--out", out, "--quiet"});
  EXPECT_EQ(again.code, 2) << again;
  EXPECT_TRUE(contains(again.err, "--force")) << again;
  EXPECT_EQ(again.err.rfind("error:", 0), 0u) << again;
  EXPECT_EQ(read_file(out + "/summary.json"), summary_before) << "the earlier results changed";

  const CliResult forced =
      run_cli(dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--force"});
  EXPECT_EQ(forced.code, 0) << forced;
  EXPECT_EQ(read_json(out + "/summary.json").at("status").text, "completed");
}

TEST(CliThreads, OneAndTwoThreadsGiveIdenticalResults) {
  const ScratchDir dir;
  std::vector<Json> summaries;
  std::vector<std::vector<double>> sigma_z;
  for (const char* threads : {"1", "2"}) {
    const std::string out = dir.file(std::string("out") + threads);
    const CliResult r =
        run_cli(dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", threads});
    ASSERT_EQ(r.code, 0) << r;
    summaries.push_back(read_json(out + "/summary.json"));
    sigma_z.push_back(read_series(out + "/results.h5").columns.at("sigma_z"));
  }
  EXPECT_EQ(summaries[0].at("threads").number(), 1.0);
  EXPECT_EQ(summaries[1].at("threads").number(), 2.0);
  for (const char* key : {"phi_A_deg", "phi_B_deg", "eps_v_B"})
    EXPECT_EQ(summaries[0].at(key).text, summaries[1].at(key).text) << key;
  ASSERT_EQ(sigma_z[0].size(), sigma_z[1].size());
  ASSERT_FALSE(sigma_z[0].empty());
  EXPECT_EQ(std::memcmp(sigma_z[0].data(), sigma_z[1].data(), sigma_z[0].size() * sizeof(double)),
            0)
      << "sigma_z differs bitwise between 1 and 2 threads";
}

TEST(CliThreads, NonPositiveThreadCountIsBadInput) {
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(dir, {"run", kSmallConfig, "--out", out, "--threads", "0"});
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "--threads")) << r;
  EXPECT_FALSE(has_results(out));
}

// ---------------------------------------------------------------------------
// --dry-run, info, --help.

TEST(CliDryRun, PrintsEveryKeyWithItsUnitAndRunsNothing) {
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(dir, {"run", kSmallConfig, "--out", out, "--dry-run", "--set",
                                    "vibration.amplitude=1.47"});
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_FALSE(has_results(out));
  EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out)) << "--dry-run wrote into --out";

  // key -> unit ("" for flags, which have none).
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"particles.count", "1"},
      {"particles.radius", "m"},
      {"particles.size_distribution", ""},
      {"particles.radius_min", "m"},
      {"particles.radius_max", "m"},
      {"particles.gradation_file", "path"},
      {"particles.density", "kg/m^3"},
      {"particles.young", "Pa"},
      {"particles.tangential_ratio", "1"},
      {"particles.damping_ratio", "1"},
      {"particles.friction", "1"},
      {"particles.compaction_friction", "1"},
      {"particles.initial_file", "path"},
      {"particles.dashpot", ""},
      {"particles.shear_geometry", ""},
      {"particles.contact_law", ""},
      {"particles.poisson", "1"},
      {"particles.restitution", "1"},
      {"particles.mindlin_rescale", ""},
      {"particles.rolling_friction", "1"},
      {"particles.rolling_damping", "1"},
      {"cell.boundary", ""},
      {"cell.size", "m"},
      {"cell.wall_friction", "1"},
      {"cell.wall_friction_rule", ""},
      {"cell.wall_young", "Pa"},
      {"cell.wall_poisson", "1"},
      {"compaction.pressure", "Pa"},
      {"compaction.stress_tolerance", "1"},
      {"compaction.unbalanced_tolerance", "1"},
      {"compaction.max_time", "s"},
      {"compaction.max_velocity", "m/s"},
      {"compaction.approach_max_velocity", "m/s"},
      {"compaction.approach_within", "1"},
      {"servo.stress_damping", "1"},
      {"servo.memory", "1"},
      {"servo.max_velocity", "m/s"},
      {"servo.count_dashpots", ""},
      {"servo.limit", ""},
      {"servo.stiffness_interval", "steps"},
      {"servo.strain_rule", ""},
      {"servo.max_strain_rate", "1/s"},
      {"integrator.dt_fraction", "1"},
      {"integrator.local_damping", "1"},
      {"integrator.skin", "1"},
      {"integrator.reorder_every", "builds"},
      {"shear.inertial_number", "1"},
      {"shear.axial_strain", "1"},
      {"shear.max_velocity", "m/s"},
      {"vibration.enabled", ""},
      {"vibration.amplitude", "1/s"},
      {"vibration.frequency", "Hz"},
      {"vibration.duration", "s"},
      {"vibration.window_periods", "periods"},
      {"vibration.strain_damping", "1"},
      {"vibration.axis", ""},
      {"vibration.mode", ""},
      {"vibration.stress_amplitude", "Pa"},
      {"vibration.max_velocity", "m/s"},
      {"output.sample_every", "steps"},
      {"output.log_interval", "s"},
      {"output.snapshot_every", "steps"},
      {"output.snapshot_stage_ends", ""},
      {"output.snapshot_contacts", ""},
      {"random.seed", "1"},
  };
  std::map<std::string, std::string> printed;  // key -> rest of its line
  for (const std::string& line : lines_of(r.out)) {
    if (line.empty() || line[0] == '#') continue;
    const auto equals = line.find(" = ");
    ASSERT_NE(equals, std::string::npos) << "unexpected line: " << line;
    std::string key = line.substr(0, equals);
    key.erase(key.find_last_not_of(' ') + 1);
    printed[key] = line.substr(equals + 3);
  }
  for (const auto& [key, unit] : expected) {
    SCOPED_TRACE(key);
    ASSERT_TRUE(printed.count(key)) << "--dry-run does not print " << key << "\n" << r.out;
    if (!unit.empty()) {
      EXPECT_TRUE(contains(printed[key], "[" + unit + "]")) << printed[key];
    }
  }
  // Every key of the config, none missing: to_toml writes each once.
  std::size_t keys_in_toml = 0;
  for (const std::string& line : lines_of(vt::to_toml(vt::Config{})))
    if (!line.empty() && line[0] != '#' && line[0] != '[' && contains(line, " = ")) ++keys_in_toml;
  EXPECT_EQ(printed.size(), keys_in_toml);
  EXPECT_EQ(printed.size(), expected.size());
  // The values are the resolved ones: the file's and the override.
  EXPECT_EQ(printed["particles.count"].substr(0, 4), "200 ");
  EXPECT_EQ(printed["vibration.amplitude"].substr(0, 5), "1.47 ");
  EXPECT_EQ(printed["shear.axial_strain"].substr(0, 6), "0.002 ");
}

TEST(CliInfo, PrintsVersionBuildAndDependencies) {
  const ScratchDir dir;
  const CliResult r = run_cli(dir, {"info"});
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, std::string("vibrotriax ") + VIBROTRIAX_VERSION)) << r;
  EXPECT_TRUE(contains(r.out, VIBROTRIAX_BUILD_TYPE)) << r;
  for (const char* item : {"build type", "SIMD", "OpenMP", "HDF5", "Eigen", "fmt", "toml++",
                           "CLI11"})
    EXPECT_TRUE(contains(r.out, item)) << item << " missing from\n" << r.out;
  // The versions are those the binary was built against.
  EXPECT_TRUE(contains(r.out, std::to_string(H5_VERS_MAJOR) + "." + std::to_string(H5_VERS_MINOR) +
                                  "." + std::to_string(H5_VERS_RELEASE)))
      << r.out;
  EXPECT_TRUE(contains(r.out, std::to_string(EIGEN_WORLD_VERSION) + "." +
                                  std::to_string(EIGEN_MAJOR_VERSION) + "." +
                                  std::to_string(EIGEN_MINOR_VERSION)))
      << r.out;
}

TEST(CliHelp, AppAndRunHelpExitZero) {
  const ScratchDir dir;
  const CliResult app = run_cli(dir, {"--help"});
  EXPECT_EQ(app.code, 0) << app;
  EXPECT_TRUE(contains(app.out, "run")) << app;
  EXPECT_TRUE(contains(app.out, "info")) << app;
  const CliResult run = run_cli(dir, {"run", "--help"});
  EXPECT_EQ(run.code, 0) << run;
  for (const char* option : {"--out", "--force", "--threads", "--set", "--dry-run", "--quiet"})
    EXPECT_TRUE(contains(run.out, option)) << option << " missing from\n" << run.out;
}

TEST(CliHelp, NoSubcommandIsBadInput) {
  const ScratchDir dir;
  const CliResult r = run_cli(dir, {});
  EXPECT_EQ(r.code, 2) << r;
}

// ---------------------------------------------------------------------------
// Bad input: exit 2, one line "error: ..." naming the problem, no results.

struct BadInput {
  std::string name;
  std::string config;  // a config file's text; empty: configs/small.toml
  std::vector<std::string> sets;
  std::vector<std::string> expected;                      // substrings of stderr
  std::vector<std::pair<std::string, std::string>> files;  // extra files (name, text)
};

// In config text, --set values and expectations, @DIR@ is the scratch directory.
std::string expand(std::string text, const std::string& dir) {
  for (std::size_t at; (at = text.find("@DIR@")) != std::string::npos;) text.replace(at, 5, dir);
  return text;
}

std::ostream& operator<<(std::ostream& os, const BadInput& b) { return os << b.name; }

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, ExitsTwoWithOneErrorLine) {
  const BadInput& c = GetParam();
  const ScratchDir dir("bad_" + c.name);
  const std::string d = dir.path().string();
  for (const auto& [name, text] : c.files) write_file(dir.file(name), expand(text, d));
  std::string config = kSmallConfig;
  if (!c.config.empty()) {
    config = dir.file("case.toml");
    write_file(config, expand(c.config, d));
  }
  const std::string out = dir.file("out");
  std::vector<std::string> args{"run", config, "--out", out, "--quiet"};
  for (const std::string& set : c.sets) {
    args.push_back("--set");
    args.push_back(expand(set, d));
  }
  const CliResult r = run_cli(dir, args);
  EXPECT_EQ(r.code, 2) << r;
  const std::vector<std::string> lines = lines_of(r.err);
  ASSERT_EQ(lines.size(), 1u) << "expected exactly one error line\n" << r;
  EXPECT_EQ(lines[0].rfind("error: ", 0), 0u) << r;
  for (const std::string& part : c.expected)
    EXPECT_TRUE(contains(r.err, expand(part, d))) << "stderr lacks '" << expand(part, d) << "'\n"
                                                   << r;
  EXPECT_FALSE(has_results(out)) << "bad input must not write results";
}

const char kGoodCsvHead[] = "x,y,z,r\n0.05,0.05,0.05,0.01\n";

INSTANTIATE_TEST_SUITE_P(
    CliTable, CliBadInput,
    ::testing::Values(
        BadInput{"unknown_key", "[particles]\ncount = 200\nradiuss = 0.01\n", {},
                 {"particles.radiuss", "case.toml:3"}, {}},
        BadInput{"unknown_section", "[particle]\ncount = 200\n", {},
                 {"'particle'", "case.toml:1"}, {}},
        BadInput{"wrong_type_string", "[particles]\ncount = \"many\"\n", {},
                 {"particles.count", "integer", "case.toml:2"}, {}},
        BadInput{"wrong_type_float_count", "[particles]\ncount = 200.5\n", {},
                 {"particles.count", "integer", "case.toml:2"}, {}},
        BadInput{"wrong_type_set", "", {"vibration.enabled=3"}, {"vibration.enabled", "boolean"},
                 {}},
        BadInput{"negative_radius", "[particles]\nradius = -0.01\n", {},
                 {"particles.radius", "case.toml:2"}, {}},
        BadInput{"zero_radius_set", "", {"particles.radius=0"}, {"particles.radius"}, {}},
        // The contact laws' keys (docs/model.md section 2.2, 2.3).
        BadInput{"negative_restitution", "[particles]\nrestitution = -0.2\n", {},
                 {"particles.restitution", "case.toml:2"}, {}},
        BadInput{"restitution_above_one", "[particles]\ncount = 200\nrestitution = 1.5\n", {},
                 {"particles.restitution", "case.toml:3"}, {}},
        BadInput{"poisson_half", "[particles]\ncontact_law = \"hertz_mindlin\"\npoisson = 0.5\n",
                 {}, {"particles.poisson", "case.toml:3"}, {}},
        BadInput{"poisson_below_minus_one", "[particles]\npoisson = -1.0\n", {},
                 {"particles.poisson", "case.toml:2"}, {}},
        BadInput{"wall_poisson_half", "[cell]\nwall_poisson = 0.6\n", {},
                 {"cell.wall_poisson", "case.toml:2"}, {}},
        BadInput{"negative_rolling_friction", "[particles]\nrolling_friction = -0.1\n", {},
                 {"particles.rolling_friction", "case.toml:2"}, {}},
        BadInput{"restitution_and_damping_ratio",
                 "[particles]\ndamping_ratio = 0.2\nrestitution = 0.5\n", {},
                 {"case.toml:3: particles.restitution", "particles.damping_ratio = 0.2 (", "case.toml:2)"},
                 {}},
        BadInput{"unknown_contact_law", "[particles]\ncontact_law = \"hertz\"\n", {},
                 {"particles.contact_law", "case.toml:2", "hertz_mindlin"}, {}},
        // Yade's law and servo (docs/yade.md).
        BadInput{"yade_shear_geometry_without_its_dashpot",
                 "[particles]\ncount = 200\nshear_geometry = \"yade\"\n", {},
                 {"case.toml:3: particles.shear_geometry", "particles.dashpot = \"yade\""}, {}},
        BadInput{"unknown_shear_geometry", "[particles]\nshear_geometry = \"scgeom\"\n", {},
                 {"particles.shear_geometry", "case.toml:2", "contact_point"}, {}},
        BadInput{"zero_stiffness_interval", "[servo]\nstiffness_interval = 0\n", {},
                 {"servo.stiffness_interval", "case.toml:2"}, {}},
        BadInput{"approach_within_one", "", {"compaction.approach_within=1"},
                 {"compaction.approach_within"}, {}},
        BadInput{"negative_approach_velocity", "[compaction]\napproach_max_velocity = -0.002\n", {},
                 {"compaction.approach_max_velocity", "case.toml:2"}, {}},
        // The periodic cell (docs/model.md section 8).
        BadInput{"periodic_cell_with_a_wall_key",
                 "[particles]\ncount = 200\n[cell]\nboundary = \"periodic\"\nwall_friction = 0.2\n",
                 {}, {"case.toml:5: cell.wall_friction", "cell.boundary", "case.toml:4"}, {}},
        BadInput{"periodic_cell_too_small", "", {"cell.boundary=periodic", "cell.size=0.04",
                                                "particles.count=2"},
                 {"cell.size", "2.1", "largest sphere diameter"}, {}},
        BadInput{"unknown_boundary", "[cell]\nboundary = \"torus\"\n", {},
                 {"cell.boundary", "case.toml:2", "periodic"}, {}},
        BadInput{"negative_max_strain_rate", "[servo]\nmax_strain_rate = -1.0\n", {},
                 {"servo.max_strain_rate", "case.toml:2"}, {}},
        BadInput{"zero_servo_velocity_limit", "", {"cell.boundary=periodic", "servo.max_velocity=0"},
                 {"servo.max_velocity"}, {}},
        // Deep overlaps across a periodic face name both rows; a centre
        // outside the box is wrapped into it (tests/unit/test_packing.cpp).
        BadInput{"periodic_overlap_across_a_face", "",
                 {"cell.boundary=periodic", "particles.initial_file=@DIR@/p.csv", "cell.size=0.1"},
                 {"@DIR@/p.csv:2 and @DIR@/p.csv:3", "across a periodic face"},
                 {{"p.csv", "x,y,z,r\n0.002,0.05,0.05,0.01\n0.099,0.05,0.05,0.01\n"}}},
        BadInput{"zero_modulus", "", {"particles.young=0"}, {"particles.young"}, {}},
        BadInput{"zero_wall_modulus", "", {"cell.wall_young=0"}, {"cell.wall_young"}, {}},
        BadInput{"dt_fraction_one", "", {"integrator.dt_fraction=1"},
                 {"integrator.dt_fraction"}, {}},
        BadInput{"count_far_too_large", "", {"particles.count=5000"},
                 {"particles.count", "cell.size"}, {}},
        // 400 spheres fill 0.34 of the cell, more than a random cloud can
        // hold: bad input (exit 2) naming the keys, not a failed run.
        BadInput{"count_cannot_be_placed", "", {"particles.count=400"},
                 {"particles.count", "cell.size"}, {}},
        // Valid-looking configs whose run would not fit in memory or never
        // end (base/limits.hpp): refused up front, naming the keys and
        // the config file.
        BadInput{"count_above_the_memory_limit", "", {"particles.count=100000001"},
                 {"particles.count", "100000000"}, {}},
        BadInput{"radius_too_small_for_the_cell", "", {"particles.radius=1e-5", "cell.size=1"},
                 {"small.toml", "particles.radius", "cell.size", "integrator.skin"}, {}},
        BadInput{"run_that_never_ends", "", {"particles.radius=1e-12", "cell.size=1e-10"},
                 {"small.toml", "time steps", "particles.radius", "integrator.dt_fraction",
                  "compaction.max_time", "vibration.duration"},
                 {}},
        BadInput{"window_longer_than_vibration", "", {"vibration.window_periods=10"},
                 {"vibration.window_periods", "vibration.duration"}, {}},
        BadInput{"missing_initial_file", "", {"particles.initial_file=@DIR@/missing.csv"},
                 {"@DIR@/missing.csv"}, {}},
        BadInput{"missing_initial_file_in_config",
                 "[particles]\ncount = 2\ninitial_file = \"missing.csv\"\n", {},
                 {"missing.csv", "particles.initial_file"}, {}},
        // A directory stands for an unreadable file (permissions do not stop root).
        BadInput{"unreadable_initial_file", "", {"particles.initial_file=@DIR@/adir.csv"},
                 {"@DIR@/adir.csv"}, {{"adir.csv/.keep", ""}}},
        BadInput{"set_without_equals", "", {"particles.count"}, {"particles.count", "key=value"},
                 {}},
        BadInput{"set_without_key", "", {"=3"}, {"key=value"}, {}},
        BadInput{"unknown_set_key", "", {"particles.colour=3"}, {"particles.colour"}, {}},
        BadInput{"malformed_toml_value", "[particles]\ncount = 200\nradius = = 0.01\n", {},
                 {"case.toml:3"}, {}},
        BadInput{"malformed_toml_header", "[particles\ncount = 200\n", {}, {"case.toml:1"}, {}},
        // A bad packing file is bad input too (exit 2, one line naming the
        // file and the line), though it is read only when the run starts.
        BadInput{"csv_malformed_row", "", {"particles.initial_file=@DIR@/bad.csv"},
                 {"@DIR@/bad.csv:3"},
                 {{"bad.csv", std::string(kGoodCsvHead) + "0.1,0.1,abc,0.01\n"}}},
        BadInput{"csv_sphere_outside_cell", "", {"particles.initial_file=@DIR@/outside.csv"},
                 {"@DIR@/outside.csv:3"},
                 {{"outside.csv", std::string(kGoodCsvHead) + "0.1,0.1,0.165,0.01\n"}}},
        BadInput{"csv_non_positive_radius", "", {"particles.initial_file=@DIR@/neg.csv"},
                 {"@DIR@/neg.csv:3"},
                 {{"neg.csv", std::string(kGoodCsvHead) + "0.1,0.1,0.1,0\n"}}},
        // Two coincident spheres: once "the run blew up at step 0" with NaN.
        BadInput{"csv_coincident_spheres", "", {"particles.initial_file=@DIR@/twice.csv"},
                 {"@DIR@/twice.csv:2 and @DIR@/twice.csv:4", "overlap"},
                 {{"twice.csv", std::string(kGoodCsvHead) + "0.1,0.1,0.1,0.01\n0.05,0.05,0.05,0.01\n"}}}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) { return param_info.param.name; });

TEST(CliBadInputFile, MissingConfigFileIsNamed) {
  const ScratchDir dir;
  const std::string config = dir.file("no_such.toml");
  const std::string out = dir.file("out");
  const CliResult r = run_cli(dir, {"run", config, "--out", out, "--quiet"});
  EXPECT_EQ(r.code, 2) << r;
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r;
  EXPECT_TRUE(contains(r.err, config)) << r;
  EXPECT_FALSE(has_results(out));
}

// ---------------------------------------------------------------------------
// Runs that fail: exit 1, the cause named, results.h5 readable and
// summary.json with status "failed".

void check_failed_outputs(const std::string& out) {
  ASSERT_TRUE(fs::exists(out + "/summary.json"));
  const Json summary = read_json(out + "/summary.json");
  EXPECT_EQ(summary.at("status").text, "failed");
  ASSERT_TRUE(summary.has("error"));
  EXPECT_FALSE(summary.at("error").text.empty());
  ASSERT_TRUE(fs::exists(out + "/results.h5"));
  SeriesData series;
  ASSERT_NO_THROW(series = read_series(out + "/results.h5"));
  for (const auto& [name, unit] : kSeriesUnits) EXPECT_TRUE(series.columns.count(name)) << name;
  EXPECT_GE(check_series_shape(series), 1u);
}

TEST(CliFailure, BlowUpExitsOneNamingStepParticleAndQuantity) {
  // An explicit dashpot is stable only for dt < (2 / omega)(sqrt(1 + z^2) - z):
  // a damping ratio of 5 cuts that to ~0.1 of the undamped limit, so dt = 0.5
  // dt_cr is far too large and the first dense contacts explode.
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(
      dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--set",
            "particles.damping_ratio=5"});
  ASSERT_EQ(r.code, 1) << r;
  EXPECT_TRUE(contains(r.err, "error:")) << r;
  const std::regex names(R"(step [0-9]+.*particle [0-9]+.*\b(x|y|z|vx|vy|vz|wx|wy|wz|fx|fy|fz) = )");
  EXPECT_TRUE(std::regex_search(r.err, names)) << "stderr should name step, particle, quantity\n"
                                               << r;
  check_failed_outputs(out);
  std::smatch step;
  const std::string err = r.err;
  if (std::regex_search(err, step, std::regex("step ([0-9]+)"))) {
    const SeriesData series = read_series(out + "/results.h5");
    ASSERT_FALSE(series.columns.at("step").empty());
    EXPECT_LE(series.columns.at("step").back(), std::stod(step[1].str()));
  }
}

TEST(CliFailure, CompactionThatDoesNotConvergeExitsOneNamingTheKey) {
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(
      dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--set",
            "compaction.max_time=0.01"});
  ASSERT_EQ(r.code, 1) << r;
  EXPECT_TRUE(contains(r.err, "error:")) << r;
  EXPECT_TRUE(contains(r.err, "compaction.max_time")) << r;
  check_failed_outputs(out);
}

}  // namespace
