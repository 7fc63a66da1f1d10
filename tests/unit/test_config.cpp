#include "config/config.hpp"

#include "base/limits.hpp"
#include "files.hpp"
#include "setup/specimen_checks.hpp"

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using vt::Config;
using vt::ConfigError;

using vt_test::ScratchDir;

// "[particles]\ncount = N\n".
std::string fmt_count(std::int64_t count) {
  return "[particles]\ncount = " + std::to_string(count) + "\n";
}

// The message of the ConfigError that a run's config from this text gets
// (parse_config, then the specimen's checks), or "" if none.
std::string parse_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    vt::check_specimen(vt::parse_config(text, "test.toml", overrides),
                       vt::SpecimenFiles::to_read, "test.toml");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST(ConfigDefaults, MatchTheSpecReferenceExperiment) {
  const Config c;
  EXPECT_EQ(c.particles.count, 1200);
  EXPECT_EQ(c.particles.radius, 0.01);
  EXPECT_EQ(c.particles.density, 1000.0);
  EXPECT_EQ(c.particles.young, 1e8);
  EXPECT_EQ(c.particles.tangential_ratio, 0.3);
  EXPECT_EQ(c.particles.damping_ratio, 0.3);
  EXPECT_EQ(c.particles.friction, 0.3);
  EXPECT_EQ(c.particles.compaction_friction, 0.0);
  EXPECT_EQ(c.particles.initial_file, "");
  EXPECT_EQ(c.cell.size, 0.3);
  EXPECT_EQ(c.cell.wall_friction, 0.0);
  EXPECT_EQ(c.cell.wall_young, 1e8);
  EXPECT_EQ(c.compaction.pressure, 40e3);
  EXPECT_EQ(c.compaction.stress_tolerance, 1e-3);
  EXPECT_EQ(c.compaction.unbalanced_tolerance, 0.01);
  EXPECT_EQ(c.servo.stress_damping, 0.25);
  EXPECT_EQ(c.servo.memory, 0.8);
  EXPECT_TRUE(c.servo.count_dashpots);
  EXPECT_EQ(c.integrator.dt_fraction, 0.5);
  EXPECT_EQ(c.integrator.local_damping, 0.2);
  EXPECT_EQ(c.shear.inertial_number, 3.16e-5);
  EXPECT_EQ(c.shear.axial_strain, 0.02);
  EXPECT_TRUE(c.vibration.enabled);
  EXPECT_EQ(c.vibration.amplitude, 0.735);
  EXPECT_EQ(c.vibration.frequency, 125.0);
  EXPECT_EQ(c.vibration.window_periods, 10.0);
  EXPECT_EQ(c.vibration.strain_damping, 0.0);
  // docs/model.md: the default vibration lasts 0.4 s = 50 cycles.
  EXPECT_DOUBLE_EQ(c.vibration.duration * c.vibration.frequency, 50.0);
}

TEST(ConfigDefaults, EmptyFileGivesTheDefaultsAndTheyValidate) {
  EXPECT_EQ(vt::parse_config("", "empty.toml"), Config{});
  EXPECT_NO_THROW(vt::validate(Config{}));
}

TEST(ConfigRoundTrip, DefaultsAreExact) {
  const Config c;
  EXPECT_EQ(vt::parse_config(vt::to_toml(c), "round-trip"), c);
}

TEST(ConfigRoundTrip, AwkwardValuesAreExact) {
  const ScratchDir dir;
  // A name that needs escaping in a TOML string.
  const fs::path pack = dir.write("pack \"q\" \\ \xc3\xa9.csv", "0,0,0,0.01\n");

  Config c;
  c.particles.count = 99'999'999;  // just under vt::kMaxParticles
  c.particles.radius = 0.1 + 0.2;                 // 0.30000000000000004
  c.particles.density = 1.0 / 3.0;
  c.particles.young = 1e8 + 1.0;  // prints without a decimal point or exponent
  c.particles.tangential_ratio = 1e-300;
  c.particles.damping_ratio = 0.0;
  c.particles.friction = std::numbers::pi;
  c.particles.compaction_friction = 5e-324;  // smallest denormal
  c.particles.initial_file = pack.string();
  c.cell.size = 1e16;  // fmt writes "1e+16"
  c.cell.wall_friction = 0.1;
  c.cell.wall_young = 2.0;
  c.compaction.pressure = 1.7976931348623157e308;
  c.compaction.stress_tolerance = 1e-5;
  c.compaction.unbalanced_tolerance = 0.011;
  c.compaction.max_time = 123456789.0;
  c.servo.stress_damping = 0.5;
  c.servo.memory = std::nextafter(1.0, 0.0);
  c.servo.max_velocity = 3.0;
  c.servo.count_dashpots = false;
  c.integrator.dt_fraction = 0.123456789012345678;
  c.integrator.local_damping = 0.0;
  c.integrator.skin = 0.7;
  c.shear.inertial_number = 1.1e-7;
  c.shear.axial_strain = 0.05;
  c.vibration.enabled = false;
  c.vibration.amplitude = 0.0;
  c.vibration.frequency = 60.0;
  c.vibration.duration = 2.5;
  c.vibration.window_periods = 3.3;
  c.vibration.strain_damping = 0.99;
  c.output.sample_every = 7;
  c.output.log_interval = 0.25;
  c.output.snapshot_every = 4'611'686'018'427'387'905;  // 2^62 + 1: not a double
  c.random.seed = 0;
  ASSERT_NO_THROW(vt::validate(c));

  const std::string text = vt::to_toml(c);
  const Config back = vt::parse_config(text, "round-trip");
  EXPECT_EQ(back, c) << text;
  EXPECT_EQ(vt::to_toml(back), text);
}

// The keys to_toml writes, in file order, as dotted names (toml++ tables
// iterate sorted, so the order is read from the text).
std::vector<std::string> written_keys(const Config& c) {
  std::vector<std::string> keys;
  std::istringstream lines(vt::to_toml(c));
  std::string section;
  for (std::string line; std::getline(lines, line);) {
    if (line.starts_with("[")) {
      section = line.substr(1, line.find(']') - 1);
    } else if (!line.empty() && !line.starts_with("#")) {
      keys.push_back(section + "." + line.substr(0, line.find(' ')));
    }
  }
  // The same keys, each once, as TOML itself sees them.
  std::size_t parsed = 0;
  for (auto&& [name, table] : toml::parse(vt::to_toml(c))) parsed += table.as_table()->size();
  EXPECT_EQ(parsed, keys.size());
  return keys;
}

TEST(ConfigRoundTrip, ToTomlWritesEveryKeyOnceInStructOrder) {
  const std::vector<std::string> expected = {
      "particles.count", "particles.radius", "particles.size_distribution",
      "particles.radius_min", "particles.radius_max", "particles.gradation_file",
      "particles.density", "particles.young",
      "particles.tangential_ratio", "particles.damping_ratio", "particles.friction",
      "particles.compaction_friction", "particles.initial_file", "particles.dashpot",
      "particles.shear_geometry", "particles.contact_law", "particles.poisson", "particles.restitution",
      "particles.mindlin_rescale", "particles.rolling_friction", "particles.rolling_damping",
      "cell.boundary", "cell.size", "cell.wall_friction", "cell.wall_friction_rule", "cell.wall_young",
      "cell.wall_poisson",
      "compaction.pressure",
      "compaction.stress_tolerance", "compaction.unbalanced_tolerance", "compaction.max_time",
      "compaction.max_velocity", "compaction.approach_max_velocity", "compaction.approach_within",
      "servo.stress_damping", "servo.memory", "servo.max_velocity",
      "servo.count_dashpots", "servo.limit", "servo.stiffness_interval", "servo.strain_rule",
      "servo.max_strain_rate",
      "integrator.dt_fraction", "integrator.local_damping", "integrator.skin",
      "integrator.reorder_every",
      "shear.inertial_number", "shear.axial_strain", "shear.max_velocity", "vibration.enabled",
      "vibration.amplitude", "vibration.frequency", "vibration.duration",
      "vibration.window_periods", "vibration.strain_damping", "vibration.axis", "vibration.mode",
      "vibration.stress_amplitude", "vibration.max_velocity", "output.sample_every", "output.log_interval",
      "output.snapshot_every", "output.snapshot_stage_ends", "output.snapshot_contacts",
      "random.seed"};
  EXPECT_EQ(written_keys(Config{}), expected);
}

TEST(ConfigRoundTrip, DoublesAlwaysReadBackAsFloats) {
  // 1e8 printed naively is "100000000", a TOML integer.
  const toml::table root = toml::parse(vt::to_toml(Config{}));
  EXPECT_TRUE(root["particles"]["young"].is_floating_point());
  EXPECT_TRUE(root["compaction"]["pressure"].is_floating_point());
  EXPECT_TRUE(root["particles"]["count"].is_integer());
}

struct BadInput {
  std::string label;
  std::string toml;
  std::vector<std::string> overrides;
  std::vector<std::string> expected;  // substrings of the message
};

TEST(ConfigErrors, EachBadInputIsReportedWithItsKey) {
  const std::vector<BadInput> cases = {
      {"unknown key", "[particles]\ncount = 10\nradiuss = 0.01\n", {},
       {"test.toml:3: unknown key 'particles.radiuss'", "did you mean 'particles.radius'?"}},
      {"unknown section", "[partcles]\nradius = 0.01\n", {},
       {"test.toml:1: unknown key 'partcles'", "did you mean 'particles'?"}},
      {"key outside its section", "seed = 4\n", {},
       {"test.toml:1: unknown key 'seed'", "did you mean 'random.seed'?"}},
      {"section that is not a table", "\nparticles = 3\n", {},
       {"test.toml:2: key 'particles' must be a table", "got integer"}},
      {"wrong type", "[particles]\nradius = \"big\"\n", {},
       {"test.toml:2: key 'particles.radius' must be a number (float), got string"}},
      {"wrong type for a flag", "[vibration]\nenabled = 1\n", {},
       {"test.toml:2: key 'vibration.enabled' must be a boolean", "got integer"}},
      {"negative radius", "[particles]\nradius = -0.01\n", {},
       {"test.toml:2: particles.radius = -0.01 must be > 0"}},
      {"zero modulus", "[particles]\n\nyoung = 0\n", {},
       {"test.toml:3: particles.young = 0.0 must be > 0"}},
      {"zero wall modulus", "[cell]\nwall_young = 0.0\n", {}, {"cell.wall_young = 0.0 must be > 0"}},
      {"zero pressure", "[compaction]\npressure = 0\n", {}, {"compaction.pressure = 0.0 must be > 0"}},
      {"negative friction", "[particles]\nfriction = -0.1\n", {},
       {"particles.friction = -0.1 must be >= 0"}},
      {"dt fraction of one", "[integrator]\ndt_fraction = 1.0\n", {},
       {"test.toml:2: integrator.dt_fraction = 1.0 must be in (0, 1)"}},
      {"float for an integer", "[particles]\ncount = 1200.0\n", {},
       {"test.toml:2: key 'particles.count' must be an integer, got float"}},
      {"float for the seed", "[random]\nseed = 1.5\n", {},
       {"key 'random.seed' must be an integer, got float"}},
      {"float for sample_every", "[output]\nsample_every = 2e1\n", {},
       {"key 'output.sample_every' must be an integer, got float"}},
      {"zero particles", "[particles]\ncount = 0\n", {}, {"particles.count = 0 must be in [1, 100000000]"}},
      {"NaN", "[particles]\nradius = nan\n", {},
       {"test.toml:2: particles.radius = nan must be a finite number"}},
      {"infinity", "[compaction]\npressure = inf\n", {},
       {"compaction.pressure = inf must be a finite number"}},
      {"bad TOML syntax", "[particles]\ncount = 10\nradius = = 3\n", {},
       {"test.toml:3:", "TOML syntax error"}},
      {"too many particles for the cell", "[particles]\ncount = 100000\n", {},
       {"particles.count = 100000", "cell.size = 0.3", "fill 15.514"}},
      {"cell smaller than a diameter", "[particles]\ncount = 1\n[cell]\nsize = 0.015\n", {},
       {"cell.size = 0.015 must be larger than one particle diameter"}},
      {"missing initial file", "[particles]\ninitial_file = \"/nonexistent/pack.csv\"\n", {},
       {"particles.initial_file", "'/nonexistent/pack.csv'"}},
      {"window longer than the vibration", "[vibration]\nwindow_periods = 100\n", {},
       {"vibration.window_periods = 100.0", "vibration.duration = 0.4"}},
      {"bad --set syntax", "", {"particles.radius"},
       {"--set particles.radius: expected key=value"}},
      {"--set without a key", "", {"=3"}, {"--set =3: expected key=value"}},
      {"unknown --set key", "", {"particles.raduis=0.02"},
       {"--set particles.raduis=0.02: unknown key 'particles.raduis'",
        "did you mean 'particles.radius'?"}},
      {"--set with a wrong type", "", {"particles.count=1.5"},
       {"--set particles.count=1.5: key 'particles.count' must be an integer, got float"}},
      {"--set a bare word for a number", "", {"cell.size=big"},
       {"--set cell.size=big: key 'cell.size' must be a number or \"auto\", got string"}},
      {"--set out of range", "[particles]\nradius = 0.02\n", {"particles.radius=-1"},
       {"--set particles.radius=-1: particles.radius = -1.0 must be > 0"}},
      {"unknown size distribution", "[particles]\nsize_distribution = \"normal\"\n", {},
       {"test.toml:2: particles.size_distribution = \"normal\" must be \"mono\", \"uniform\" or "
        "\"gradation\""}},
      {"inverted radius range",
       "[particles]\nsize_distribution = \"uniform\"\nradius_min = 0.02\nradius_max = 0.01\n", {},
       {"particles.radius_min = 0.02 and particles.radius_max = 0.01", "radius_min <= radius_max"}},
      {"gradation without a file", "[particles]\nsize_distribution = \"gradation\"\n", {},
       {"particles.gradation_file is needed"}},
      {"unreadable gradation file",
       "[particles]\nsize_distribution = \"gradation\"\ngradation_file = \"/nonexistent/g.csv\"\n",
       {}, {"particles.gradation_file: cannot read '/nonexistent/g.csv'"}},
      {"unknown axis", "[vibration]\naxis = \"w\"\n", {},
       {"test.toml:2: vibration.axis = \"w\" must be \"x\", \"y\" or \"z\""}},
      {"unknown axis from --set", "", {"vibration.axis=w"},
       {"--set vibration.axis=w: vibration.axis = \"w\" must be \"x\", \"y\" or \"z\""}},
      {"a choice of the wrong type", "[vibration]\naxis = 2\n", {},
       {"test.toml:2: key 'vibration.axis' must be one of \"x\", \"y\" or \"z\", got integer"}},
      {"unknown servo limit", "[servo]\nlimit = \"yade\"\n", {},
       {"test.toml:2: servo.limit = \"yade\" must be \"after_filter\" or \"before_filter\""}},
      {"unknown dashpot", "[particles]\ndashpot = \"hertz\"\n", {},
       {"test.toml:2: particles.dashpot = \"hertz\" must be \"linear\" or \"yade\""}},
      {"negative stage velocity limit", "[shear]\nmax_velocity = -1.0\n", {},
       {"shear.max_velocity"}},
      {"unknown mode", "[vibration]\nmode = \"stress\"\n", {},
       {"test.toml:2: vibration.mode = \"stress\" must be \"strain_rate\", \"axial_stress\" or \"pulse\""}},
      {"stress amplitude pulling sigma_z below zero",
       "[vibration]\nmode = \"axial_stress\"\nstress_amplitude = 5e4\n", {},
       {"vibration.stress_amplitude = 50000.0 Pa must be below compaction.pressure = 40000.0 Pa"}},
      {"axial stress on another axis", "[vibration]\nmode = \"axial_stress\"\naxis = \"x\"\n"
       "stress_amplitude = 1e4\n",
       {},
       {"test.toml:2: vibration.mode", "vibration.axis = \"x\" (test.toml:3) must be \"z\""}},
      {"automatic cell for a packing file",
       "[particles]\ninitial_file = \"" VT_SOURCE_DIR "/configs/small.toml\"\n[cell]\nsize = \"auto\"\n",
       {}, {"cell.size = \"auto\" sizes the cell of a random cloud"}},
      {"a word for the cell size", "[cell]\nsize = \"big\"\n", {},
       {"test.toml:2: key 'cell.size' must be a number or \"auto\", got string"}},
      {"polydisperse sample too large for its cell",
       "[particles]\nsize_distribution = \"uniform\"\nradius_min = 0.005\nradius_max = 0.02\n"
       "count = 5000\n", {}, {"the particles.size_distribution fill", "cell.size = 0.3"}},
  };
  for (const BadInput& bad : cases) {
    SCOPED_TRACE(bad.label);
    const std::string message = parse_error(bad.toml, bad.overrides);
    ASSERT_FALSE(message.empty()) << "accepted";
    for (const std::string& part : bad.expected) {
      EXPECT_NE(message.find(part), std::string::npos) << "message: " << message;
    }
  }
}

TEST(ConfigErrors, ValidateChecksConfigsBuiltInCode) {
  Config c;
  c.integrator.dt_fraction = 1.0;
  EXPECT_THROW(vt::validate(c), ConfigError);
  c = Config{};
  c.particles.radius = std::nan("");
  EXPECT_THROW(vt::validate(c), ConfigError);
  c = Config{};
  c.particles.count = 50000;  // a random cloud too dense for its cell: the specimen's check
  EXPECT_NO_THROW(vt::validate(c));
  EXPECT_THROW(vt::check_specimen(c, vt::SpecimenFiles::to_read), ConfigError);
}

// Configs that look valid but whose run would not fit in memory or would
// never end (base/limits.hpp) are refused, naming the keys involved
// and the source.
TEST(ConfigLimits, ParticleCountIsBoundedByMemory) {
  // At the limit (in a cell large enough to hold the cloud) it is accepted.
  const std::string at_limit =
      fmt_count(vt::kMaxParticles) + "[cell]\nsize = 12.0\n";
  EXPECT_EQ(parse_error(at_limit), "");
  const std::string message = parse_error(fmt_count(vt::kMaxParticles + 1) + "[cell]\nsize = 12.0\n");
  EXPECT_NE(message.find("test.toml:2: particles.count = 100000001"), std::string::npos) << message;
  EXPECT_NE(message.find("100000000"), std::string::npos) << message;
  Config c;
  c.particles.count = std::numeric_limits<std::int64_t>::max();
  c.cell.size = 1e6;
  EXPECT_THROW(vt::validate(c), ConfigError);
}

TEST(ConfigLimits, NeighbourBinCountIsBounded) {
  // 1 m in bins of 2.2e-5 m: 9.4e13 bins (the bins' int overflowed).
  const std::string message = parse_error("[particles]\nradius = 1e-5\n[cell]\nsize = 1.0\n");
  for (const char* part : {"test.toml: ", "cell.size", "particles.radius", "integrator.skin",
                           "1073741824"})
    EXPECT_NE(message.find(part), std::string::npos) << part << " missing from: " << message;
  // A coarser radius in the same cell is fine (about 3.4e6 bins).
  EXPECT_EQ(parse_error("[particles]\nradius = 3e-3\n[cell]\nsize = 1.0\n"), "");
}

TEST(ConfigLimits, RunsThatWouldNeverEndAreRefused) {
  // r = 1e-12 m: dt = 1.6e-15 s, about 3e15 steps for the default protocol.
  std::string message = parse_error("[particles]\nradius = 1e-12\n[cell]\nsize = 1e-10\n");
  for (const char* part : {"test.toml: ", "time steps", "particles.radius", "particles.density",
                           "particles.young", "integrator.dt_fraction", "compaction.max_time",
                           "shear.axial_strain", "vibration.duration"})
    EXPECT_NE(message.find(part), std::string::npos) << part << " missing from: " << message;
  // A strain rate so small that the shear to point A never ends.
  message = parse_error("[shear]\ninertial_number = 1e-300\n");
  EXPECT_NE(message.find("shear.inertial_number"), std::string::npos) << message;
  EXPECT_NE(message.find("time steps"), std::string::npos) << message;
  // Each duration counts: a long enough compaction limit alone trips it.
  // Defaults: dt = 1.58e-5 s, so 1e10 steps is about 1.6e5 s.
  EXPECT_EQ(parse_error("[compaction]\nmax_time = 1e5\n"), "");
  message = parse_error("[compaction]\nmax_time = 1e6\n");
  EXPECT_NE(message.find("compaction.max_time = 1000000.0"), std::string::npos) << message;
  message = parse_error("[vibration]\nduration = 1e6\n");
  EXPECT_NE(message.find("vibration.duration = 1000000.0"), std::string::npos) << message;
}

TEST(ConfigLimits, CrossFieldErrorsNameTheFileAndTheLines) {
  const ScratchDir dir;
  const fs::path file = dir.write("crowded.toml", "[particles]\ncount = 5000\n");
  try {
    vt::load_run_config(file.string());
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(file.string() + ": particles.count = 5000", 0), 0u) << message;
  }
  // A check across keys begins at the line of the key it is about, and
  // names the lines of the others.
  const std::string window = parse_error("[vibration]\nfrequency = 40.0\nwindow_periods = 100\n");
  EXPECT_EQ(window.rfind("test.toml:3: vibration.window_periods = 100", 0), 0u) << window;
  EXPECT_NE(window.find("40.0 Hz (test.toml:2)"), std::string::npos) << window;
  // A key left at its default has no line: the file then begins the message.
  EXPECT_EQ(parse_error("[particles]\nsize_distribution = \"gradation\"\n")
                .rfind("test.toml:2: particles.gradation_file", 0),
            0u);
}

TEST(ConfigErrors, NoVibrationNoWindowCheck) {
  EXPECT_EQ(parse_error("[vibration]\nenabled = false\nwindow_periods = 100\n"), "");
}

TEST(ConfigErrors, FillLimitIsAtTheRandomCloudFraction) {
  // 0.30 of a 0.3 m cube holds 1933.7 spheres of radius 0.01 (random
  // sequential placement jams not far above).
  EXPECT_EQ(parse_error("", {"particles.count=1933"}), "");
  EXPECT_NE(parse_error("", {"particles.count=1934"}), "");
}

TEST(ConfigOverrides, OverrideTheFileValueAndTheLastWins) {
  const std::string file = "[particles]\nradius = 0.02\ncount = 10\n";
  const Config c = vt::parse_config(
      file, "test.toml",
      {"particles.radius=0.005", " particles.count = 20 ", "particles.count=30",
       "vibration.enabled=false", "random.seed=42"});
  EXPECT_EQ(c.particles.radius, 0.005);
  EXPECT_EQ(c.particles.count, 30);
  EXPECT_FALSE(c.vibration.enabled);
  EXPECT_EQ(c.random.seed, 42);
}

TEST(ConfigOverrides, BareAndQuotedStrings) {
  const ScratchDir dir;
  const std::string pack = dir.write("pack.csv", "0,0,0,0.01\n").string();
  EXPECT_EQ(vt::parse_config("", "t", {"particles.initial_file=" + pack}).particles.initial_file,
            pack);
  EXPECT_EQ(vt::parse_config("", "t", {"particles.initial_file=\"" + pack + "\""})
                .particles.initial_file,
            pack);
}

TEST(ConfigOverrides, IntegersAreAcceptedForFloats) {
  const Config c = vt::parse_config("[compaction]\npressure = 40000\n", "t", {"cell.size=1"});
  EXPECT_EQ(c.compaction.pressure, 40000.0);
  EXPECT_EQ(c.cell.size, 1.0);
}

TEST(ConfigLoad, InitialFileIsRelativeToTheConfigFile) {
  const ScratchDir dir;
  const fs::path pack = dir.write("runs/pack.csv", "0,0,0,0.01\n");
  const fs::path config = dir.write("runs/run.toml", "[particles]\ninitial_file = \"pack.csv\"\n");
  const Config c = vt::load_run_config(config.string());
  EXPECT_TRUE(fs::path(c.particles.initial_file).is_absolute()) << c.particles.initial_file;
  EXPECT_TRUE(fs::equivalent(c.particles.initial_file, pack));
}

TEST(ConfigLoad, RelativeInitialFileMissingNextToTheConfig) {
  const ScratchDir dir;
  const fs::path config = dir.write("run.toml", "[particles]\ninitial_file = \"nope.csv\"\n");
  try {
    vt::load_run_config(config.string());
    FAIL() << "accepted a missing initial file";
  } catch (const ConfigError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("particles.initial_file"), std::string::npos) << message;
    EXPECT_NE(message.find((dir.path() / "nope.csv").string()), std::string::npos) << message;
  }
}

TEST(ConfigLoad, ErrorsNameTheFile) {
  const ScratchDir dir;
  const std::string missing = (dir.path() / "missing.toml").string();
  try {
    vt::load_run_config(missing);
    FAIL() << "read a missing file";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find(missing), std::string::npos) << error.what();
  }
  const std::string bad = dir.write("bad.toml", "[cell]\nsize = -1\n").string();
  try {
    vt::load_run_config(bad);
    FAIL() << "accepted a negative cell size";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find(bad + ":2: cell.size = -1.0 must be > 0"),
              std::string::npos)
        << error.what();
  }
}

TEST(ConfigLoad, OverridesApplyToLoadedFiles) {
  const ScratchDir dir;
  const fs::path config = dir.write("run.toml", "[vibration]\namplitude = 0.5\n");
  EXPECT_EQ(vt::load_run_config(config.string()).vibration.amplitude, 0.5);
  EXPECT_EQ(vt::load_run_config(config.string(), {"vibration.amplitude=1.47"}).vibration.amplitude,
            1.47);
}

TEST(ConfigDescribe, OneAlignedLinePerKey) {
  const std::string text = vt::describe(Config{});
  std::istringstream lines(text);
  std::vector<std::string> rows;
  for (std::string line; std::getline(lines, line);) rows.push_back(line);
  const std::vector<std::string> keys = written_keys(Config{});
  ASSERT_EQ(rows.size(), keys.size());
  const std::size_t equals_column = rows.front().find(" = ");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].rfind(keys[i] + " ", 0), 0u) << rows[i];
    EXPECT_EQ(rows[i].find(" = "), equals_column) << rows[i];
  }
  EXPECT_NE(text.find("compaction.pressure"), std::string::npos);
  EXPECT_NE(text.find("40000.0"), std::string::npos);
  EXPECT_NE(text.find("[Pa]"), std::string::npos);
  EXPECT_NE(text.find("[kg/m^3]"), std::string::npos);
}

}  // namespace

// docs/configuration.md's table of every key is the registry's own
// (vibrotriax keys --markdown): a key added, renamed or given another
// default, unit or description fails here until scripts/update-key-table.sh
// has written the table again.
TEST(ConfigDocs, KeyTableIsTheRegistrys) {
  std::ifstream doc(std::string(VT_SOURCE_DIR) + "/docs/configuration.md");
  ASSERT_TRUE(doc) << "no docs/configuration.md";
  std::string table;
  bool inside = false, ended = false;
  for (std::string line; std::getline(doc, line);) {
    if (line.starts_with("<!-- keys:end")) {
      ended = inside;
      break;
    }
    if (inside) table += line + "\n";
    if (line.starts_with("<!-- keys:begin")) inside = true;
  }
  ASSERT_TRUE(ended) << "docs/configuration.md has no keys:begin ... keys:end block";
  EXPECT_EQ(table, vt::keys_markdown()) << "run scripts/update-key-table.sh";
}

// The table names every key once, with the default --dry-run prints.
TEST(ConfigDocs, KeyTableAgreesWithDescribe) {
  std::map<std::string, std::string> table;  // key -> default, as TOML
  std::istringstream rows(vt::keys_markdown());
  for (std::string row; std::getline(rows, row);) {
    if (!row.starts_with("| `")) continue;
    const auto key_end = row.find("` | `");
    const auto value_end = row.find("` |", key_end + 5);
    ASSERT_NE(value_end, std::string::npos) << row;
    std::string value = row.substr(key_end + 5, value_end - key_end - 5);
    for (auto at = value.find("\\|"); at != std::string::npos; at = value.find("\\|", at))
      value.erase(at, 1);
    EXPECT_TRUE(table.emplace(row.substr(3, key_end - 3), value).second) << "twice: " << row;
  }
  std::size_t described = 0;
  std::istringstream lines(vt::describe(Config{}));
  for (std::string line; std::getline(lines, line); ++described) {
    const auto equals = line.find(" = ");
    std::string key = line.substr(0, equals);
    key.erase(key.find_last_not_of(' ') + 1);
    ASSERT_TRUE(table.count(key)) << "not in the table: " << key;
    EXPECT_EQ(line.substr(equals + 3, table[key].size() + 1), table[key] + " ") << key;
  }
  EXPECT_EQ(described, table.size());
  EXPECT_GT(described, 40u);
}
