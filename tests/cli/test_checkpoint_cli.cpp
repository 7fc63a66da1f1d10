// Checkpoints and restarts through the real command line: `run
// --checkpoint-every`, `resume`, `inspect`, forks with `run
// --from-checkpoint`, SIGINT/SIGTERM and kill -9. Every restarted run must
// end with outputs equal to an uninterrupted run's, bit for bit (results.h5,
// the physics of summary.json, the final checkpoint). The outputs are read
// with the HDF5 C library and the JSON reader of cli_test_support.hpp, not
// with the project's own readers.
//
// Two reference runs are shared by all tests (built on first use): the small
// config with a periodic checkpoint every 2000 steps, and the same config
// with a vibration of 0.4 s (~25,000 steps, checkpoints every 1000 steps)
// that leaves time to stop a run in the middle of its vibration.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <random>
#include <thread>
#include <chrono>
#include <cstdlib>
#include <utility>
#include <vector>

#include "bits.hpp"
#include "cli_test_support.hpp"
#include "h5_contents.hpp"

namespace {

using namespace vt_cli_test;

// Bounds on every wait: one CLI run, and reaching a point of a run.
constexpr double kRunSeconds = 120.0;
constexpr double kReachSeconds = 60.0;

// ---------------------------------------------------------------------------
// Checkpoint files of a run directory.

// The step of DIR/checkpoints/step-<12 digits>.h5, or -1 for any other name.
std::int64_t periodic_step(const fs::path& file) {
  static const std::regex name(R"(step-([0-9]{12})\.h5)");
  std::smatch match;
  const std::string filename = file.filename().string();
  if (!std::regex_match(filename, match, name)) return -1;
  return std::stoll(match[1].str());
}

// The periodic checkpoints of a run directory, by step.
std::map<std::int64_t, fs::path> periodic_checkpoints(const fs::path& run_dir) {
  std::map<std::int64_t, fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_dir / "checkpoints", ec))
    if (const std::int64_t step = periodic_step(entry.path()); step >= 0)
      files[step] = entry.path();
  return files;
}

std::int64_t newest_periodic_step(const fs::path& run_dir) {
  const auto files = periodic_checkpoints(run_dir);
  return files.empty() ? -1 : files.rbegin()->first;
}

std::set<std::string> checkpoint_names(const fs::path& run_dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_dir / "checkpoints", ec))
    names.insert(entry.path().filename().string());
  return names;
}

// The "name   value" lines of `vibrotriax inspect`, by name.
std::map<std::string, std::string> inspect_fields(const std::string& out) {
  std::map<std::string, std::string> fields;
  static const std::regex line(R"(^([a-z][a-z ]*[a-z])\s{2,}(.*)$)");
  for (const std::string& text : lines_of(out)) {
    std::smatch match;
    if (std::regex_match(text, match, line)) fields[match[1].str()] = match[2].str();
  }
  return fields;
}

// `vibrotriax inspect FILE` must succeed; returns its fields.
std::map<std::string, std::string> inspect_ok(const ScratchDir& scratch, const std::string& file) {
  const CliResult r = run_cli_bounded(scratch, {"inspect", file}, 30);
  EXPECT_EQ(r.code, 0) << r;
  return inspect_fields(r.out);
}

std::int64_t inspected_step(const ScratchDir& scratch, const std::string& file) {
  const auto fields = inspect_ok(scratch, file);
  const auto it = fields.find("step");
  return it == fields.end() ? -1 : std::stoll(it->second);
}

// ---------------------------------------------------------------------------
// Reference runs.

enum class Stage { Compaction, Shear, Vibration };

const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::Compaction: return "compaction";
    case Stage::Shear: return "shear";
    case Stage::Vibration: return "vibration";
  }
  return "?";
}

struct ReferenceRun {
  std::unique_ptr<ScratchDir> scratch;
  std::string config = kSmallConfig;
  std::string out;                  // the run directory
  std::vector<std::string> sets;    // --set arguments of the config
  std::string every;                // its --checkpoint-every
  CliResult result;
  std::map<std::string, std::int64_t> named_steps;  // end-compaction.h5 -> step, ...
  std::int64_t end_compaction_step = -1, point_a_step = -1, final_step = -1;

  // The step of a checkpoint file of this run (named or periodic).
  std::int64_t step_of(const fs::path& file) const {
    if (const std::int64_t step = periodic_step(file); step >= 0) return step;
    const auto it = named_steps.find(file.filename().string());
    return it == named_steps.end() ? -1 : it->second;
  }
  // The periodic checkpoint of `stage` nearest the middle of the stage.
  std::optional<std::pair<std::int64_t, fs::path>> mid_stage_checkpoint(Stage stage) const {
    const std::int64_t lo = stage == Stage::Compaction ? 0
                            : stage == Stage::Shear    ? end_compaction_step
                                                       : point_a_step;
    const std::int64_t hi = stage == Stage::Compaction ? end_compaction_step
                            : stage == Stage::Shear    ? point_a_step
                                                       : final_step;
    std::optional<std::pair<std::int64_t, fs::path>> best;
    for (const auto& [step, path] : periodic_checkpoints(out))
      if (step > lo && step < hi &&
          (!best || std::llabs(2 * step - lo - hi) < std::llabs(2 * best->first - lo - hi)))
        best = {step, path};
    return best;
  }
  // `run CONFIG SETS... EXTRA...` with the reference's config.
  std::vector<std::string> run_args(const std::string& out_dir,
                                    const std::vector<std::string>& extra) const {
    std::vector<std::string> args{"run", config};
    for (const std::string& set : sets) args.insert(args.end(), {"--set", set});
    args.insert(args.end(), {"--out", out_dir, "--threads", "1", "--quiet"});
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
};

std::unique_ptr<ReferenceRun> make_reference(const std::string& tag,
                                             const std::vector<std::string>& sets,
                                             const std::string& every,
                                             const std::string& keep = "1000",
                                             const std::string& program = "") {
  auto ref = std::make_unique<ReferenceRun>();
  ref->scratch = std::make_unique<ScratchDir>("ckref_" + tag);
  // A test program: the small config's sections with `program`'s stages.
  if (!program.empty())
    ref->config = ref->scratch->write("program.toml", read_file(kSmallConfig) + program).string();
  ref->out = ref->scratch->file("run");
  ref->sets = sets;
  ref->every = every;
  ref->result = run_cli_bounded(*ref->scratch,
                                ref->run_args(ref->out, {"--checkpoint-every", every, "--keep", keep}),
                                kRunSeconds);
  if (ref->result.code != 0) return ref;
  // Every stage's end: end-compaction, point-A, final, and a program's others.
  for (const auto& entry : fs::directory_iterator(fs::path(ref->out) / "checkpoints"))
    if (periodic_step(entry.path()) < 0)
      ref->named_steps[entry.path().filename().string()] =
          inspected_step(*ref->scratch, entry.path().string());
  ref->end_compaction_step = ref->named_steps["end-compaction.h5"];
  ref->point_a_step = ref->named_steps["point-A.h5"];
  ref->final_step = ref->named_steps["final.h5"];
  return ref;
}

// configs/small.toml, a periodic checkpoint every 2000 steps, all kept.
const ReferenceRun& small_reference() {
  static const std::unique_ptr<ReferenceRun> ref = make_reference("small", {}, "2000steps");
  return *ref;
}

// The small config with a vibration of 0.4 s, checkpoints every 1000 steps.
const std::vector<std::string> kLongVibration = {"vibration.duration=0.4",
                                                 "vibration.window_periods=10"};
const ReferenceRun& long_reference() {
  static const std::unique_ptr<ReferenceRun> ref =
      make_reference("long", kLongVibration, "1000steps");
  return *ref;
}

// configs/small.toml with vibration.amplitude = 1.2, run from the start;
// periodic checkpoints every 0.05 s of simulated time, the last two kept.
const ReferenceRun& amplitude_reference() {
  static const std::unique_ptr<ReferenceRun> ref =
      make_reference("amplitude", {"vibration.amplitude=1.2"}, "0.05sim", "2");
  return *ref;
}

// configs/small.toml with Hertz-Mindlin and rolling resistance, its dashpot
// too: every array of the laws' state goes through the checkpoints.
const ReferenceRun& hertz_rolling_reference() {
  static const std::unique_ptr<ReferenceRun> ref = make_reference(
      "hertz",
      {"particles.contact_law=hertz_mindlin", "particles.restitution=0.37",
       "particles.rolling_friction=0.1", "particles.rolling_damping=0.3"},
      "2000steps");
  return *ref;
}

// configs/small.toml with Yade's law and servo (configs/yade-compatible.toml's
// keys and the two caps): the pairs' last normals, a stale wall stiffness
// and the second cap's latch go through the checkpoints.
const ReferenceRun& yade_reference() {
  static const std::unique_ptr<ReferenceRun> ref = make_reference(
      "yade",
      {"particles.dashpot=\"yade\"", "particles.shear_geometry=\"yade\"",
       "servo.stiffness_interval=10", "servo.limit=\"before_filter\"",
       "servo.count_dashpots=false", "compaction.max_velocity=0.1",
       "compaction.approach_max_velocity=0.01", "compaction.stress_tolerance=0.02",
       "compaction.unbalanced_tolerance=0.05"},
      "2000steps");
  return *ref;
}

// configs/small.toml in a periodic cell: the box's velocity gradient and
// the slots' image shifts go through the checkpoints.
const ReferenceRun& periodic_reference() {
  static const std::unique_ptr<ReferenceRun> ref =
      make_reference("periodic", {"cell.boundary=\"periodic\""}, "2000steps");
  return *ref;
}

// configs/small.toml cycled by stress: the amplitude's gain and the period
// in progress go through the checkpoints.
const ReferenceRun& axial_stress_reference() {
  static const std::unique_ptr<ReferenceRun> ref = make_reference(
      "axial", {"vibration.mode=\"axial_stress\"", "vibration.stress_amplitude=1e4"}, "1000steps");
  return *ref;
}

// A test program of every kind of stage on the small config: a vibration
// in strain, a rest, a second vibration in stress (about sigma_z at its own
// start, not A's) and the shear resumed. Each stage's state goes through
// the checkpoints: the stage index, the second vibration's mean stress,
// the resumed shear's recovery.
const std::string kEveryKindOfStage = R"(
[[stage]]
kind = "compaction"

[[stage]]
kind = "shear"

[[stage]]
kind = "vibration"
periods = 3

[[stage]]
kind = "rest"
duration = 0.02

[[stage]]
kind = "vibration"
mode = "axial_stress"
stress_amplitude = 1.0e4
periods = 3

[[stage]]
kind = "shear"
axial_strain = 0.004
)";
const ReferenceRun& program_reference() {
  static const std::unique_ptr<ReferenceRun> ref =
      make_reference("program", {}, "500steps", "1000", kEveryKindOfStage);
  return *ref;
}

#define ASSERT_REFERENCE_OK(ref)                                                     \
  do {                                                                               \
    ASSERT_EQ((ref).result.code, 0) << "the reference run failed\n" << (ref).result; \
    ASSERT_GT((ref).end_compaction_step, 0);                                         \
    ASSERT_GT((ref).point_a_step, (ref).end_compaction_step);                        \
    ASSERT_GT((ref).final_step, (ref).point_a_step);                                 \
  } while (0)

// A copy of the reference's run directory as it stood when the checkpoint at
// `step` was written: every checkpoint newer than it removed, nothing else
// touched (results.h5 and summary.json stay those of the finished run).
// Returns the names of the checkpoints removed.
std::vector<std::string> copy_run_as_of(const ReferenceRun& ref, std::int64_t step,
                                        const std::string& dest) {
  fs::copy(ref.out, dest, fs::copy_options::recursive);
  std::vector<std::string> removed;
  for (const auto& entry : fs::directory_iterator(fs::path(dest) / "checkpoints")) {
    const std::int64_t file_step = ref.step_of(entry.path());
    EXPECT_GE(file_step, 0) << "unexpected file " << entry.path();
    if (file_step > step) removed.push_back(entry.path().filename().string());
  }
  for (const std::string& name : removed) fs::remove(fs::path(dest) / "checkpoints" / name);
  return removed;
}

// ---------------------------------------------------------------------------
// Comparisons with the reference.

using vt_test::same_bits;

// Every column of the series, sample for sample, and of the periods table,
// bitwise (NaN equals NaN); with `prefix_only`, `got` may be shorter (a run
// stopped early).
void expect_same_table(const std::string& expected_path, const std::string& got_path,
                       const std::string& group, bool prefix_only) {
  SCOPED_TRACE(group + " of " + got_path + " against " + expected_path);
  SeriesData expected, got;
  ASSERT_NO_THROW(expected = read_series(expected_path, group));
  ASSERT_NO_THROW(got = read_series(got_path, group)) << got_path << " is not readable";
  ASSERT_FALSE(expected.columns.empty());
  std::vector<std::string> expected_names, got_names;
  for (const auto& [name, values] : expected.columns) expected_names.push_back(name);
  for (const auto& [name, values] : got.columns) got_names.push_back(name);
  ASSERT_EQ(got_names, expected_names) << "the tables have different columns";
  EXPECT_EQ(got.units, expected.units);
  EXPECT_TRUE(got.config == expected.config) << "the root attribute 'config' differs";
  const std::size_t rows = expected.columns.begin()->second.size();
  for (const auto& [name, values] : expected.columns) {
    const std::vector<double>& other = got.columns.at(name);
    if (prefix_only) {
      EXPECT_LE(other.size(), values.size()) << group << "/" << name << " has more rows";
    } else {
      EXPECT_EQ(values.size(), rows) << group << "/" << name;
      EXPECT_EQ(other.size(), values.size()) << group << "/" << name << ": row count differs";
    }
    const std::size_t n = std::min(other.size(), values.size());
    for (std::size_t i = 0; i < n; ++i)
      if (!same_bits(values[i], other[i])) {
        ADD_FAILURE() << group << "/" << name << " differs first at row " << i << " (of " << n
                      << "): expected " << values[i] << ", got " << other[i];
        break;
      }
  }
}

void expect_same_series(const std::string& expected_path, const std::string& got_path,
                        bool prefix_only = false) {
  expect_same_table(expected_path, got_path, "series", prefix_only);
  SeriesData got;
  ASSERT_NO_THROW(got = read_series(got_path));
  for (const auto& [name, values] : got.columns)
    EXPECT_GE(values.size(), 1u) << "series/" << name << " is empty";
  expect_same_table(expected_path, got_path, "periods", prefix_only);
}

// A series that starts from a saved state (a fork): every column equals the
// `expected` series' rows from the one at the fork's first step to the end.
void expect_series_continues(const std::string& expected_path, const std::string& got_path) {
  SCOPED_TRACE("series of " + got_path + " against the tail of " + expected_path);
  SeriesData expected, got;
  ASSERT_NO_THROW(expected = read_series(expected_path));
  ASSERT_NO_THROW(got = read_series(got_path)) << got_path << " is not readable";
  ASSERT_TRUE(got.columns.count("step") && !got.columns.at("step").empty());
  const std::vector<double>& steps = expected.columns.at("step");
  const auto first = std::find(steps.begin(), steps.end(), got.columns.at("step").front());
  ASSERT_NE(first, steps.end()) << "the reference has no sample at the fork's first step";
  const auto offset = static_cast<std::size_t>(first - steps.begin());
  EXPECT_EQ(got.units, expected.units);
  for (const auto& [name, values] : expected.columns) {
    ASSERT_TRUE(got.columns.count(name)) << "series/" << name << " is missing";
    const std::vector<double>& other = got.columns.at(name);
    ASSERT_EQ(other.size(), values.size() - offset) << "series/" << name;
    for (std::size_t i = 0; i < other.size(); ++i)
      if (!same_bits(values[offset + i], other[i])) {
        ADD_FAILURE() << "series/" << name << " differs first at row " << i << ": expected "
                      << values[offset + i] << ", got " << other[i];
        break;
      }
  }
}

// Wall-clock and per-session profile fields, which may differ between two
// runs of the same physics (parallel regions and barriers per step average
// over the session and depend on the thread count; `host` is what the
// machine did to the session).
bool is_wall_clock(const std::string& path) {
  static const std::set<std::string> top = {
      "wall_seconds",      "particle_steps_per_second", "threads",         "profile_seconds",
      "parallel_regions_per_step", "barriers_per_step", "serial_fraction", "host"};
  if (top.count(path)) return true;
  return path.starts_with("stages.") && path.ends_with(".wall_seconds");
}

void compare_json(const Json& expected, const Json& got, const std::string& path) {
  if (is_wall_clock(path)) return;
  const std::string where = path.empty() ? "<root>" : path;
  ASSERT_EQ(static_cast<int>(got.kind), static_cast<int>(expected.kind)) << where;
  switch (expected.kind) {
    case Json::Kind::Object:
      EXPECT_EQ(got.keys, expected.keys) << "the keys of " << where << " differ";
      for (std::size_t i = 0; i < expected.keys.size(); ++i)
        if (const Json* other = got.find(expected.keys[i]))
          compare_json(expected.values[i], *other,
                       path.empty() ? expected.keys[i] : path + "." + expected.keys[i]);
      break;
    case Json::Kind::Array:
      ASSERT_EQ(got.values.size(), expected.values.size()) << where;
      for (std::size_t i = 0; i < expected.values.size(); ++i)
        compare_json(expected.values[i], got.values[i], path + "[" + std::to_string(i) + "]");
      break;
    case Json::Kind::Boolean: EXPECT_EQ(got.boolean, expected.boolean) << where; break;
    default: EXPECT_EQ(got.text, expected.text) << where;  // numbers: the literal text
  }
}

// The physics of summary.json: these keys exactly (their number text), and
// every other field that is not wall-clock time.
void expect_same_summary(const std::string& expected_path, const std::string& got_path) {
  SCOPED_TRACE("summary " + got_path + " against " + expected_path);
  ASSERT_TRUE(fs::exists(got_path));
  Json expected, got;
  ASSERT_NO_THROW(expected = read_json(expected_path));
  ASSERT_NO_THROW(got = read_json(got_path));
  EXPECT_EQ(got.at("status").text, "completed");
  for (const char* key :
       {"phi_A_deg", "phi_B_deg", "delta_phi_deg", "sigma_z_A", "sigma_z_B", "eps_v_A", "eps_v_B",
        "compaction_stress_error", "compaction_unbalanced_force", "total_steps",
        "lateral_stress_mean_shear", "lateral_stress_mean_final"}) {
    ASSERT_TRUE(expected.has(key)) << key;
    ASSERT_TRUE(got.has(key)) << key;
    EXPECT_EQ(got.at(key).kind, Json::Kind::Number) << key;
    EXPECT_EQ(got.at(key).text, expected.at(key).text) << key;
  }
  const Json& stages = expected.at("stages");
  ASSERT_TRUE(got.has("stages"));
  ASSERT_EQ(got.at("stages").keys, stages.keys);
  for (std::size_t i = 0; i < stages.keys.size(); ++i)
    for (const char* key : {"steps", "sim_seconds"})
      EXPECT_EQ(got.at("stages").values[i].at(key).text, stages.values[i].at(key).text)
          << "stages." << stages.keys[i] << "." << key;
  compare_json(expected, got, "");
}

// Two checkpoints of the same state: every dataset bitwise equal, except the
// wall-clock records of run/; every root attribute equal.
void expect_same_checkpoint(const std::string& expected_path, const std::string& got_path,
                            const std::set<std::string>& also_ignored = {}) {
  SCOPED_TRACE("checkpoint " + got_path + " against " + expected_path);
  ASSERT_TRUE(fs::exists(got_path)) << got_path << " is missing";
  H5Contents expected, got;
  ASSERT_NO_THROW(expected = read_h5_contents(expected_path));
  ASSERT_NO_THROW(got = read_h5_contents(got_path));
  static const std::set<std::string> wall_clock = {"run/wall_seconds", "run/stage_wall_seconds",
                                                   "run/stages/wall_seconds"};
  for (const char* group :
       {"particles/", "pairs/", "wall_contacts/", "walls/", "protocol/", "simulation/"}) {
    const bool present = std::any_of(expected.bytes.begin(), expected.bytes.end(),
                                     [&](const auto& d) { return d.first.starts_with(group); });
    EXPECT_TRUE(present) << "the checkpoint has no datasets under " << group;
  }
  std::vector<std::string> expected_names, got_names;
  for (const auto& [name, shape] : expected.shapes) expected_names.push_back(name);
  for (const auto& [name, shape] : got.shapes) got_names.push_back(name);
  ASSERT_EQ(got_names, expected_names) << "the checkpoints hold different datasets";
  for (const auto& [name, data] : expected.bytes) {
    if (wall_clock.count(name) || also_ignored.count(name)) continue;
    EXPECT_EQ(got.shapes.at(name), expected.shapes.at(name)) << name;
    EXPECT_TRUE(got.bytes.at(name) == data) << name << " differs";
  }
  std::vector<std::string> expected_attributes, got_attributes;
  for (const auto& [name, value] : expected.root_attributes) expected_attributes.push_back(name);
  for (const auto& [name, value] : got.root_attributes) got_attributes.push_back(name);
  EXPECT_EQ(got_attributes, expected_attributes) << "the root attributes differ";
  for (const auto& [name, value] : expected.root_attributes) {
    const auto it = got.root_attributes.find(name);
    if (it != got.root_attributes.end()) {
      EXPECT_TRUE(it->second == value) << "the root attribute '" << name << "' differs";
    }
  }
}

// results.h5, summary.json and the named checkpoints `checkpoints` of a
// restarted run equal the reference's.
void expect_same_outputs(const ReferenceRun& ref, const std::string& got_dir,
                         const std::vector<std::string>& checkpoints) {
  expect_same_series(ref.out + "/results.h5", got_dir + "/results.h5");
  expect_same_summary(ref.out + "/summary.json", got_dir + "/summary.json");
  for (const std::string& name : checkpoints)
    expect_same_checkpoint(ref.out + "/checkpoints/" + name, got_dir + "/checkpoints/" + name);
}

// ---------------------------------------------------------------------------
// Damaging files.

// A copy of `source` cut to the given fraction of its size (a torn write).
void write_truncated_copy(const std::string& source, const std::string& dest, double fraction) {
  std::string bytes = read_file(source);
  bytes.resize(static_cast<std::size_t>(static_cast<double>(bytes.size()) * fraction));
  write_file(dest, bytes);
}

void flip_byte(const std::string& path, std::size_t offset) {
  std::string bytes = read_file(path);
  if (offset >= bytes.size()) throw std::runtime_error("offset past the end of " + path);
  bytes[offset] = static_cast<char>(~static_cast<unsigned char>(bytes[offset]));
  write_file(path, bytes);
}

// Where a (contiguous) dataset's values are in the file, and their size.
std::pair<std::size_t, std::size_t> dataset_location(const std::string& path,
                                                     const std::string& name) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot open " + path);
  const hid_t dataset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  const haddr_t offset = dataset < 0 ? HADDR_UNDEF : H5Dget_offset(dataset);
  const hsize_t size = dataset < 0 ? 0 : H5Dget_storage_size(dataset);
  if (dataset >= 0) H5Dclose(dataset);
  H5Fclose(file);
  if (offset == HADDR_UNDEF || size == 0)
    throw std::runtime_error(name + " of " + path + " has no contiguous storage");
  return {static_cast<std::size_t>(offset), static_cast<std::size_t>(size)};
}

// The checkpoint's own header: the first 512 bytes of the file (HDF5's user
// block) hold "vibrotriax checkpoint\nformat N\nchecksum HEX\n", the checksum
// covering every byte after the header.
constexpr std::size_t kHeaderBytes = 512;

std::string read_header(const std::string& path) {
  std::string bytes = read_file(path);
  bytes.resize(std::min(bytes.size(), kHeaderBytes));
  std::string header(bytes.begin(), bytes.end());
  return header.substr(0, header.find('\0'));
}

// Replaces the header's text (padded with NULs to its fixed size).
void write_header(const std::string& path, const std::string& header) {
  std::string bytes = read_file(path);
  if (bytes.size() < kHeaderBytes || header.size() > kHeaderBytes)
    throw std::runtime_error("no room for a header in " + path);
  std::fill(bytes.begin(), bytes.begin() + kHeaderBytes, '\0');
  std::copy(header.begin(), header.end(), bytes.begin());
  write_file(path, bytes);
}

// The header's checksum of the bytes after it (format 2), written here from
// the format's description rather than from src/io/checksum.cpp: every 8-byte
// little-endian word, the last one zero-padded, is xor-ed into the state,
// which then goes through splitmix64's finalizer; the byte count is mixed in
// the same way at the end. 16 hex digits.
std::uint64_t splitmix64_finalizer(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

std::string checksum_after_header(const std::string& path) {
  const std::string bytes = read_file(path);
  std::uint64_t state = 0x9e3779b97f4a7c15ull;
  for (std::size_t i = kHeaderBytes; i < bytes.size(); i += 8) {
    std::uint64_t word = 0;
    for (std::size_t k = 0; k < 8 && i + k < bytes.size(); ++k)
      word |= std::uint64_t{static_cast<unsigned char>(bytes[i + k])} << (8 * k);
    state = splitmix64_finalizer(state ^ word);
  }
  state = splitmix64_finalizer(state ^ (bytes.size() - kHeaderBytes));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(state));
  return hex;
}

// Replaces a variable-length string attribute of the root group.
void rewrite_root_string_attribute(const std::string& path, const std::string& name,
                                   const std::string& text) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot open " + path + " for writing");
  const hid_t attribute = H5Aopen(file, name.c_str(), H5P_DEFAULT);
  const hid_t stored = attribute < 0 ? -1 : H5Aget_type(attribute);
  herr_t status = -1;
  if (stored >= 0 && H5Tis_variable_str(stored) > 0) {
    const hid_t memory = H5Tcopy(H5T_C_S1);
    H5Tset_size(memory, H5T_VARIABLE);
    H5Tset_cset(memory, H5Tget_cset(stored));
    const char* value = text.c_str();
    status = H5Awrite(attribute, memory, &value);
    H5Tclose(memory);
  }
  if (stored >= 0) H5Tclose(stored);
  if (attribute >= 0) H5Aclose(attribute);
  H5Fclose(file);
  if (status < 0) throw std::runtime_error("cannot rewrite attribute " + name + " of " + path);
}

std::string read_root_string(const std::string& path, const std::string& name) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot open " + path);
  const auto value = read_string_attribute(file, name.c_str());
  H5Fclose(file);
  if (!value) throw std::runtime_error(path + " has no string attribute " + name);
  return *value;
}

// The path in "stopped by SIG... after writing PATH".
std::string written_checkpoint(const std::string& err) {
  std::smatch match;
  static const std::regex written(R"(after writing (\S+))");
  return std::regex_search(err, match, written) ? match[1].str() : std::string();
}

// `resume DIR` with the reference's schedule, every periodic checkpoint kept.
std::vector<std::string> resume_args(const std::string& dir, const std::string& every,
                                     const std::string& threads = "1") {
  return {"resume", dir, "--threads", threads, "--quiet", "--checkpoint-every", every,
          "--keep", "1000"};
}

// ===========================================================================
// 1. Restart equality: resume from the middle of each stage.

std::ostream& operator<<(std::ostream& os, Stage stage) { return os << stage_name(stage); }

class CheckpointCliRestart : public ::testing::TestWithParam<Stage> {};

TEST_P(CheckpointCliRestart, ResumeFromMidStageEqualsTheUninterruptedRun) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const Stage stage = GetParam();
  const auto chosen = ref.mid_stage_checkpoint(stage);
  ASSERT_TRUE(chosen.has_value()) << "no periodic checkpoint inside the " << stage_name(stage);
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  const std::vector<std::string> removed = copy_run_as_of(ref, chosen->first, dir);
  ASSERT_TRUE(std::count(removed.begin(), removed.end(), "final.h5"));

  const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every), kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, chosen->second.filename().string() + " (step " +
                                  std::to_string(chosen->first) + ", " + stage_name(stage) + ")"))
      << "resume did not start from the newest checkpoint\n" << r;
  // Every checkpoint the resumed run wrote again equals the reference's.
  expect_same_outputs(ref, dir, removed);
}

INSTANTIATE_TEST_SUITE_P(CheckpointCliStages, CheckpointCliRestart,
                         ::testing::Values(Stage::Compaction, Stage::Shear, Stage::Vibration),
                         [](const ::testing::TestParamInfo<Stage>& param_info) {
                           return std::string(stage_name(param_info.param));
                         });

TEST(CheckpointCliRestartThreads, TwoThreadsFromMidShearEqualTheOneThreadRun) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const auto chosen = ref.mid_stage_checkpoint(Stage::Shear);
  ASSERT_TRUE(chosen.has_value());
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  copy_run_as_of(ref, chosen->first, dir);
  const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every, "2"), kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_EQ(read_json(dir + "/summary.json").at("threads").text, "2");
  expect_same_outputs(ref, dir, {"point-A.h5", "final.h5"});
}

// The reference's run directory as of the checkpoint at `step`, resumed on
// two threads: every output equals the uninterrupted run's, bit for bit.
void expect_resume_equals_reference(const ReferenceRun& ref, std::int64_t step) {
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  const std::vector<std::string> removed = copy_run_as_of(ref, step, dir);
  const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every, "2"), kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  expect_same_outputs(ref, dir, removed);
}

// Resumed from the middle of each stage, on two threads, the Hertz-Mindlin
// run with rolling resistance writes what it wrote uninterrupted, bit for
// bit: results, summary and every later checkpoint, the laws' arrays
// (pairs/tdx, pairs/mrx, ...) and the rolling losses among them.
TEST(CheckpointCliRestartLaws, HertzMindlinWithRollingResumesBitwiseFromEachStage) {
  const ReferenceRun& ref = hertz_rolling_reference();
  ASSERT_REFERENCE_OK(ref);
  const H5Contents point_a = read_h5_contents(ref.out + "/checkpoints/point-A.h5");
  for (const char* law_state : {"pairs/tdx", "pairs/mrx", "pairs/rdx", "wall_contacts/mry",
                                "energy/dissipated_rolling"})
    EXPECT_TRUE(point_a.shapes.count(law_state)) << "point-A.h5 lacks " << law_state;
  for (const Stage stage : {Stage::Compaction, Stage::Shear, Stage::Vibration}) {
    SCOPED_TRACE(stage_name(stage));
    const auto chosen = ref.mid_stage_checkpoint(stage);
    ASSERT_TRUE(chosen.has_value());
    expect_resume_equals_reference(ref, chosen->first);
  }
}

TEST(CheckpointCliRestartLaws, YadeLawAndServoResumeBitwiseFromEachStage) {
  const ReferenceRun& ref = yade_reference();
  ASSERT_REFERENCE_OK(ref);
  const H5Contents point_a = read_h5_contents(ref.out + "/checkpoints/point-A.h5");
  for (const char* state : {"pairs/nox", "pairs/noy", "pairs/noz", "protocol/approaching"})
    EXPECT_TRUE(point_a.shapes.count(state)) << "point-A.h5 lacks " << state;
  // Each stage's middle, and the compaction's last periodic checkpoint: by
  // then its second cap has latched (asserted), which the resume must keep.
  std::vector<std::pair<std::int64_t, fs::path>> chosen;
  for (const Stage stage : {Stage::Compaction, Stage::Shear, Stage::Vibration}) {
    const auto middle = ref.mid_stage_checkpoint(stage);
    ASSERT_TRUE(middle.has_value()) << stage_name(stage);
    chosen.push_back(*middle);
  }
  std::pair<std::int64_t, fs::path> last_compaction{-1, {}};
  for (const auto& [step, path] : periodic_checkpoints(ref.out))
    if (step < ref.end_compaction_step && step > last_compaction.first) last_compaction = {step, path};
  ASSERT_GT(last_compaction.first, chosen.front().first);
  ASSERT_TRUE(read_h5_contents(last_compaction.second.string()).shapes.count("protocol/approaching"))
      << last_compaction.second << ": the second cap has not latched by then";
  chosen.push_back(last_compaction);
  for (const auto& [step, path] : chosen) {
    SCOPED_TRACE(path.filename().string());
    expect_resume_equals_reference(ref, step);
  }
}

TEST(CheckpointCliRestartLaws, PeriodicCellResumesBitwiseFromEachStage) {
  const ReferenceRun& ref = periodic_reference();
  ASSERT_REFERENCE_OK(ref);
  const H5Contents point_a = read_h5_contents(ref.out + "/checkpoints/point-A.h5");
  for (const char* state : {"cell/velocity_gradient", "pairs/sx", "pairs/sy", "pairs/sz"})
    EXPECT_TRUE(point_a.shapes.count(state)) << "point-A.h5 lacks " << state;
  for (const Stage stage : {Stage::Compaction, Stage::Shear, Stage::Vibration}) {
    SCOPED_TRACE(stage_name(stage));
    const auto chosen = ref.mid_stage_checkpoint(stage);
    ASSERT_TRUE(chosen.has_value());
    expect_resume_equals_reference(ref, chosen->first);
  }
}

TEST(CheckpointCliRestartLaws, AxialStressCyclingResumesBitwiseMidVibration) {
  const ReferenceRun& ref = axial_stress_reference();
  ASSERT_REFERENCE_OK(ref);
  const auto chosen = ref.mid_stage_checkpoint(Stage::Vibration);
  ASSERT_TRUE(chosen.has_value());
  EXPECT_TRUE(read_h5_contents(chosen->second.string()).shapes.count("protocol/stress_gain"))
      << chosen->second;
  expect_resume_equals_reference(ref, chosen->first);
}

// Resumed from the middle of each stage after A, the program writes what it
// wrote uninterrupted, bit for bit.
TEST(CheckpointCliRestartProgram, EveryKindOfStageResumesBitwise) {
  const ReferenceRun& ref = program_reference();
  ASSERT_REFERENCE_OK(ref);
  const std::vector<std::pair<std::string, std::string>> stages = {
      {"point-A.h5", "end-vibration.h5"},
      {"end-vibration.h5", "end-rest.h5"},
      {"end-rest.h5", "end-vibration-2.h5"},
      {"end-vibration-2.h5", "final.h5"}};
  // What each stage's middle must hold besides the reference's fields.
  const std::vector<std::vector<std::string>> held = {
      {"run/stages/end_sigma_z"}, {"protocol/stage_index", "run/stages/end_sigma_z"},
      {"protocol/stage_index", "protocol/vibration_sigma_z", "protocol/stress_gain"},
      {"protocol/stage_index", "protocol/recovery_from_eps_z"}};
  for (std::size_t k = 0; k < stages.size(); ++k) {
    SCOPED_TRACE(stages[k].first + " .. " + stages[k].second);
    ASSERT_TRUE(ref.named_steps.count(stages[k].first) && ref.named_steps.count(stages[k].second));
    const std::int64_t lo = ref.named_steps.at(stages[k].first);
    const std::int64_t hi = ref.named_steps.at(stages[k].second);
    std::optional<std::pair<std::int64_t, fs::path>> middle;
    for (const auto& [step, path] : periodic_checkpoints(ref.out))
      if (step > lo && step < hi && (!middle || std::llabs(2 * step - lo - hi) <
                                                     std::llabs(2 * middle->first - lo - hi)))
        middle = {step, path};
    ASSERT_TRUE(middle.has_value());
    const H5Contents state = read_h5_contents(middle->second.string());
    for (const std::string& name : held[k])
      EXPECT_TRUE(state.shapes.count(name)) << middle->second << " lacks " << name;
    expect_resume_equals_reference(ref, middle->first);
  }
}

TEST(CheckpointCliRestartChain, ResumeInterruptedAndResumedAgainEqualsTheUninterruptedRun) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const auto chosen = ref.mid_stage_checkpoint(Stage::Compaction);
  ASSERT_TRUE(chosen.has_value());
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  copy_run_as_of(ref, chosen->first, dir);

  // First resume, stopped by SIGTERM once it has written a checkpoint in the shear.
  {
    CliProcess first(scratch, resume_args(dir, ref.every));
    const bool reached = wait_until(
        [&] { return newest_periodic_step(dir) > ref.end_compaction_step || !first.running(); },
        kReachSeconds);
    ASSERT_TRUE(reached) << "the first resume wrote no checkpoint in the shear in time";
    ASSERT_TRUE(first.running()) << "the first resume ended before it could be stopped\n"
                                 << first.wait(1);
    first.send(SIGTERM);
    const CliResult r = first.wait(kRunSeconds);
    ASSERT_EQ(r.code, 128 + SIGTERM) << r;
    EXPECT_TRUE(contains(r.err, "continue with: vibrotriax resume " + dir)) << r;
    const std::string written = written_checkpoint(r.err);
    ASSERT_TRUE(fs::exists(written)) << r;
    EXPECT_EQ(inspect_ok(scratch, written)["stage"], "shear");
  }
  // Second resume, to the end.
  const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every), kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, ", shear)")) << r;
  expect_same_outputs(ref, dir, {"point-A.h5", "final.h5"});
}

// ===========================================================================
// 2. kill -9 in the middle of the vibration, then resume.

TEST(CheckpointCliKill, KillNineDuringVibrationThenResumeEqualsTheUninterruptedRun) {
  const ReferenceRun& ref = long_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  CliProcess run(scratch, ref.run_args(dir, {"--checkpoint-every", ref.every}));
  // Well into the vibration: a few periodic checkpoints past point A.
  const std::int64_t target = ref.point_a_step + 3000;
  const bool reached =
      wait_until([&] { return newest_periodic_step(dir) > target || !run.running(); },
                 kReachSeconds);
  ASSERT_TRUE(reached) << "no checkpoint past step " << target << " in time";
  ASSERT_TRUE(run.running()) << "the run ended before it could be killed\n" << run.wait(1);
  run.send(SIGKILL);
  const CliResult killed = run.wait(30);
  ASSERT_EQ(killed.signal, SIGKILL) << killed;
  EXPECT_FALSE(fs::exists(dir + "/summary.json")) << "a killed run cannot have summarised";

  const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every), kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, ", vibration)")) << r;
  expect_same_outputs(ref, dir, {"final.h5"});
}

// ===========================================================================
// 2b. Nothing lost: results.h5 damaged as a crash or a torn write leaves it
// (truncated, zeroed, flipped, gone), and kill -9 at random moments, some in
// the middle of a series or journal write; resume rebuilds results.h5 from
// the journal (results.journal) and the finished run equals the
// uninterrupted one.

enum class Damage { TruncatedHalf, TruncatedToZero, ZeroedPage, FlippedBytes, Deleted };

std::ostream& operator<<(std::ostream& os, Damage d) {
  const char* names[] = {"truncated to half", "truncated to zero", "4 KiB zeroed",
                         "bytes flipped", "deleted"};
  return os << names[static_cast<int>(d)];
}

void damage_results(const std::string& path, Damage d) {
  std::string bytes = read_file(path);
  switch (d) {
    case Damage::TruncatedHalf: bytes.resize(bytes.size() / 2); break;
    case Damage::TruncatedToZero: bytes.clear(); break;
    case Damage::ZeroedPage:  // a torn 4 KiB page in the middle, the issue's eps_y case
      std::fill(bytes.begin() + static_cast<long>(bytes.size() / 2),
                bytes.begin() + static_cast<long>(std::min(bytes.size(), bytes.size() / 2 + 4096)), 0);
      break;
    case Damage::FlippedBytes:
      for (std::size_t k = bytes.size() / 3; k < bytes.size(); k += bytes.size() / 7)
        bytes[k] = static_cast<char>(~static_cast<unsigned char>(bytes[k]));
      break;
    case Damage::Deleted: fs::remove(path); return;
  }
  write_file(path, bytes);
}

class CheckpointCliDamagedResults : public ::testing::TestWithParam<Damage> {};

TEST_P(CheckpointCliDamagedResults, ResumeRebuildsResultsFromTheJournal) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const auto chosen = ref.mid_stage_checkpoint(Stage::Shear);
  ASSERT_TRUE(chosen.has_value());
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  copy_run_as_of(ref, chosen->first, dir);
  fs::remove(dir + "/summary.json");
  damage_results(dir + "/results.h5", GetParam());
  const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every), kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  expect_same_outputs(ref, dir, {"point-A.h5", "final.h5"});
}

INSTANTIATE_TEST_SUITE_P(EachDamage, CheckpointCliDamagedResults,
                         ::testing::Values(Damage::TruncatedHalf, Damage::TruncatedToZero,
                                           Damage::ZeroedPage, Damage::FlippedBytes,
                                           Damage::Deleted));

// A damaged finished results.h5 is not read as numbers: Fletcher32 on every
// chunk makes the read fail, naming the dataset.
TEST(CheckpointCliDamagedResults, AZeroedChunkOfAFinishedFileFailsToRead) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  const std::string path = scratch.file("results.h5");
  fs::copy_file(ref.out + "/results.h5", path);
  // Zero the first chunk of series/eps_y (its address from HDF5 itself).
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t dataset = H5Dopen2(file, "series/eps_y", H5P_DEFAULT);
  ASSERT_GE(dataset, 0);
  haddr_t address = HADDR_UNDEF;
  hsize_t chunk_bytes = 0;
  const hsize_t origin = 0;
  unsigned filter_mask = 0;
  ASSERT_GE(H5Dget_chunk_info_by_coord(dataset, &origin, &filter_mask, &address, &chunk_bytes), 0);
  H5Dclose(dataset);
  H5Fclose(file);
  std::string bytes = read_file(path);
  std::fill_n(bytes.begin() + static_cast<long>(address), std::min<hsize_t>(chunk_bytes, 4096), 0);
  write_file(path, bytes);
  EXPECT_THROW(read_series(path), std::exception) << "damaged data read back as numbers";
}

TEST(CheckpointCliKill, KillNineAtRandomMomentsThenResumeEqualsTheUninterruptedRun) {
  const ReferenceRun& ref = long_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  // Slow row writes (every results.h5 column and each half of a journal
  // record sleeps), so that some kills land inside one.
  setenv("VIBROTRIAX_TEST_WRITE_DELAY_MS", "5", 1);
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> delay_ms(50, 1500);
  int kills = 0;
  for (int attempt = 0; attempt < 6; ++attempt) {
    const bool fresh = !fs::exists(dir + "/checkpoints") || checkpoint_names(dir).empty();
    CliProcess run(scratch, fresh ? ref.run_args(dir, {"--checkpoint-every", ref.every})
                                  : resume_args(dir, ref.every));
    // Kill only once a checkpoint is there to resume from.
    wait_until([&] { return !checkpoint_names(dir).empty() || !run.running(); }, kReachSeconds);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    if (!run.running()) break;
    run.send(SIGKILL);
    const CliResult killed = run.wait(30);
    if (killed.signal == SIGKILL) ++kills;
  }
  unsetenv("VIBROTRIAX_TEST_WRITE_DELAY_MS");
  std::printf("[ measured ] %d kill -9 at random moments survived\n", kills);
  EXPECT_GE(kills, 4) << "the run ended before the kills";
  if (!fs::exists(dir + "/summary.json") ||
      read_json(dir + "/summary.json").at("status").text != "completed") {
    const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every), kRunSeconds);
    ASSERT_EQ(r.code, 0) << r;
  }
  expect_same_outputs(ref, dir, {"final.h5"});
}

// ===========================================================================
// 3. A crash during a checkpoint write: a stale temporary file and a torn
// newest checkpoint.

TEST(CheckpointCliTornWrite, SkipsTheTornNewestAndIgnoresTheTemporary) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const auto chosen = ref.mid_stage_checkpoint(Stage::Shear);
  ASSERT_TRUE(chosen.has_value());
  const auto periodic = periodic_checkpoints(ref.out);
  auto next = periodic.upper_bound(chosen->first);
  ASSERT_NE(next, periodic.end());
  const auto torn = *next;
  ASSERT_NE(++next, periodic.end());
  const auto in_progress = *next;

  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  copy_run_as_of(ref, chosen->first, dir);
  const std::string torn_path = dir + "/checkpoints/" + torn.second.filename().string();
  const std::string tmp_path =
      dir + "/checkpoints/" + in_progress.second.filename().string() + ".tmp";
  write_truncated_copy(torn.second.string(), torn_path, 0.5);
  write_truncated_copy(in_progress.second.string(), tmp_path, 0.5);

  const CliResult r = run_cli_bounded(scratch, resume_args(dir, ref.every), kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.err, "skipping")) << "resume must say that it skipped the torn file\n"
                                           << r;
  EXPECT_TRUE(contains(r.err, torn_path)) << "the skipping line must name the torn file\n" << r;
  EXPECT_TRUE(contains(r.out, chosen->second.filename().string() + " (step " +
                                  std::to_string(chosen->first)))
      << "resume must start from the newest valid checkpoint\n" << r;
  expect_same_outputs(ref, dir, {"point-A.h5", "final.h5", torn.second.filename().string()});
  for (const std::string& name : checkpoint_names(dir))
    EXPECT_FALSE(name.ends_with(".tmp")) << name << " left behind";
}

// ===========================================================================
// 4. SIGTERM and SIGINT in each stage.

struct SignalCase {
  int signal;
  Stage stage;
};

std::ostream& operator<<(std::ostream& os, const SignalCase& c) {
  return os << (c.signal == SIGINT ? "SIGINT" : "SIGTERM") << " in the " << stage_name(c.stage);
}

class CheckpointCliSignal : public ::testing::TestWithParam<SignalCase> {};

TEST_P(CheckpointCliSignal, StopsWithACheckpointAndResumesToTheUninterruptedResult) {
  const SignalCase c = GetParam();
  // The vibration of the small config is too short to be sure to stop a run
  // inside it: that stage uses the long-vibration reference.
  const ReferenceRun& ref = c.stage == Stage::Vibration ? long_reference() : small_reference();
  ASSERT_REFERENCE_OK(ref);
  const std::int64_t after = c.stage == Stage::Compaction ? 0
                             : c.stage == Stage::Shear    ? ref.end_compaction_step
                                                          : ref.point_a_step;
  const std::string every = c.stage == Stage::Compaction ? "500steps" : "1000steps";
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  CliResult r;
  {
    // In the compaction (the shortest stage, ~5,000 steps here) the first
    // checkpoint comes early, so that the signal is sure to arrive in it.
    CliProcess run(scratch, ref.run_args(dir, {"--checkpoint-every", every}));
    const bool reached =
        wait_until([&] { return newest_periodic_step(dir) > after || !run.running(); },
                   kReachSeconds);
    ASSERT_TRUE(reached) << "no checkpoint in the " << stage_name(c.stage) << " in time";
    ASSERT_TRUE(run.running()) << "the run ended before the signal\n" << run.wait(1);
    run.send(c.signal);
    r = run.wait(kRunSeconds);
  }
  const std::string signal_name = c.signal == SIGINT ? "SIGINT" : "SIGTERM";
  EXPECT_EQ(r.code, 128 + c.signal) << r;
  EXPECT_TRUE(contains(r.err, "stopped by " + signal_name + " after writing ")) << r;
  EXPECT_TRUE(contains(r.err, "continue with: vibrotriax resume " + dir)) << r;
  const std::string written = written_checkpoint(r.err);
  ASSERT_TRUE(!written.empty() && fs::exists(written)) << "no checkpoint named or written\n" << r;
  EXPECT_EQ(inspect_ok(scratch, written)["stage"], stage_name(c.stage))
      << "the signal was meant to arrive in the " << stage_name(c.stage);
  // The samples so far are readable and are those of the uninterrupted run.
  expect_same_series(ref.out + "/results.h5", dir + "/results.h5", /*prefix_only=*/true);
  if (fs::exists(dir + "/summary.json")) {
    EXPECT_NE(read_json(dir + "/summary.json").at("status").text, "completed");
  }

  const CliResult resumed = run_cli_bounded(scratch, resume_args(dir, every), kRunSeconds);
  ASSERT_EQ(resumed.code, 0) << resumed;
  EXPECT_TRUE(contains(resumed.out, fs::path(written).filename().string())) << resumed;
  expect_same_outputs(ref, dir, {"point-A.h5", "final.h5"});
}

INSTANTIATE_TEST_SUITE_P(
    CheckpointCliStages, CheckpointCliSignal,
    ::testing::Values(SignalCase{SIGTERM, Stage::Compaction}, SignalCase{SIGINT, Stage::Compaction},
                      SignalCase{SIGTERM, Stage::Shear}, SignalCase{SIGINT, Stage::Shear},
                      SignalCase{SIGTERM, Stage::Vibration}, SignalCase{SIGINT, Stage::Vibration}),
    [](const ::testing::TestParamInfo<SignalCase>& param_info) {
      return std::string(param_info.param.signal == SIGINT ? "SIGINT_" : "SIGTERM_") +
             stage_name(param_info.param.stage);
    });

// ===========================================================================
// 5. Corrupt and mismatched files: exit 2 and one error line from both
// `inspect` and `resume --from`, never a crash or a hang.

struct BadFile {
  std::string name;
  std::vector<std::string> expected_any;  // stderr holds at least one of these
};

// Makes the bad file of case `name` at `path` from the good checkpoint `good`.
void make_bad_file(const std::string& name, const std::string& good, const std::string& path) {
  if (name == "missing") return;
  if (name == "empty") return write_file(path, {});
  if (name == "text") return write_file(path, "this is not a checkpoint\n");
  if (name == "truncated") return write_truncated_copy(good, path, 0.5);
  fs::copy_file(good, path);
  if (name == "flipped_middle_byte") return flip_byte(path, fs::file_size(path) / 2);
  if (name == "flipped_payload_byte") {
    const auto [offset, size] = dataset_location(path, "particles/x");
    flip_byte(path, offset + size / 2);
    // The flip is in the values (HDF5 reads them changed), not elsewhere.
    EXPECT_NE(read_h5_contents(path).bytes.at("particles/x"),
              read_h5_contents(good).bytes.at("particles/x"));
    return;
  }
  if (name == "sign_bits_flipped") {
    // vx[0] and vx[1] negated: two flips of bit 63, which cancelled in the
    // format-1 checksum.
    const auto [offset, size] = dataset_location(path, "particles/vx");
    ASSERT_GE(size, 16u);
    std::string bytes = read_file(path);
    bytes[offset + 7] = static_cast<char>(bytes[offset + 7] ^ 0x80);
    bytes[offset + 15] = static_cast<char>(bytes[offset + 15] ^ 0x80);
    write_file(path, bytes);
    const auto vx = read_h5_contents(path).bytes.at("particles/vx");
    const auto original = read_h5_contents(good).bytes.at("particles/vx");
    ASSERT_EQ(vx.size(), original.size());
    double changed[2], before[2];
    std::memcpy(changed, vx.data(), 16);
    std::memcpy(before, original.data(), 16);
    EXPECT_EQ(changed[0], -before[0]);
    EXPECT_EQ(changed[1], -before[1]);
    EXPECT_NE(vx, original);
    return;
  }
  if (name == "older_format") {
    // A format-1 file: the same layout, the old header (its checksum is
    // never looked at, the format is refused first).
    const std::string header = read_header(path);
    const std::string older = std::regex_replace(header, std::regex("\nformat [0-9]+\n"),
                                                 "\nformat 1\n");
    ASSERT_NE(older, header) << "no format line in the header:\n" << header;
    return write_header(path, older);
  }
  if (name == "newer_format") {
    const std::string header = read_header(path);
    const std::string newer = std::regex_replace(header, std::regex("\nformat [0-9]+\n"),
                                                 "\nformat 99\n");
    ASSERT_NE(newer, header) << "no format line in the header:\n" << header;
    return write_header(path, newer);
  }
  if (name == "tampered_config" || name == "tampered_config_resealed") {
    const std::string config = read_root_string(path, "config");
    const std::regex amplitude(R"(amplitude = [^\n#]*)");
    const std::string tampered = std::regex_replace(config, amplitude, "amplitude = 1.2 ");
    ASSERT_NE(tampered, config) << "no vibration.amplitude in the stored config";
    rewrite_root_string_attribute(path, "config", tampered);
    if (name == "tampered_config") return;
    // As if the tamperer knew the checksum too: only the config hash is left
    // to notice.
    const std::string header = read_header(path);
    const std::string resealed = std::regex_replace(
        header, std::regex("\nchecksum [0-9a-f]+\n"), "\nchecksum " + checksum_after_header(path) + "\n");
    ASSERT_NE(resealed, header) << "no checksum line in the header:\n" << header;
    return write_header(path, resealed);
  }
  FAIL() << "unknown case " << name;
}

struct BadFileCase {
  BadFile file;
  bool resume;  // resume --from, else inspect
};

std::ostream& operator<<(std::ostream& os, const BadFileCase& c) {
  return os << c.file.name << (c.resume ? " (resume --from)" : " (inspect)");
}

class CheckpointCliBadFile : public ::testing::TestWithParam<BadFileCase> {};

TEST_P(CheckpointCliBadFile, ExitsTwoWithOneErrorLine) {
  const BadFileCase& c = GetParam();
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const auto good = ref.mid_stage_checkpoint(Stage::Shear);
  ASSERT_TRUE(good.has_value());
  const ScratchDir scratch;
  const std::string bad = scratch.file(c.file.name + ".h5");
  make_bad_file(c.file.name, good->second.string(), bad);
  if (HasFatalFailure()) return;

  std::string dir;
  std::string results_before, summary_before;
  std::set<std::string> checkpoints_before;
  CliResult r;
  if (c.resume) {
    dir = scratch.file("run");
    copy_run_as_of(ref, good->first, dir);
    results_before = read_file(dir + "/results.h5");
    summary_before = read_file(dir + "/summary.json");
    checkpoints_before = checkpoint_names(dir);
    r = run_cli_bounded(scratch, {"resume", dir, "--from", bad, "--threads", "1", "--quiet"}, 60);
  } else {
    r = run_cli_bounded(scratch, {"inspect", bad}, 60);
  }
  ASSERT_FALSE(r.timed_out) << r;
  EXPECT_EQ(r.signal, 0) << "crashed\n" << r;
  EXPECT_EQ(r.code, 2) << r;
  const std::vector<std::string> lines = lines_of(r.err);
  ASSERT_EQ(lines.size(), 1u) << "expected exactly one error line\n" << r;
  EXPECT_EQ(lines[0].rfind("error: ", 0), 0u) << r;
  EXPECT_TRUE(contains(r.err, bad)) << "the message must name the file\n" << r;
  EXPECT_TRUE(std::any_of(c.file.expected_any.begin(), c.file.expected_any.end(),
                          [&](const std::string& part) { return contains(r.err, part); }))
      << "stderr names none of " << ::testing::PrintToString(c.file.expected_any) << "\n"
      << r;
  if (c.resume) {
    EXPECT_TRUE(read_file(dir + "/results.h5") == results_before) << "results.h5 changed";
    EXPECT_EQ(read_file(dir + "/summary.json"), summary_before) << "summary.json changed";
    EXPECT_EQ(checkpoint_names(dir), checkpoints_before) << "the checkpoints changed";
  }
}

const std::vector<BadFile> kBadFiles = {
    {"missing", {"cannot read the checkpoint"}},
    {"empty", {"not a vibrotriax checkpoint", "not a checkpoint"}},
    {"text", {"not a vibrotriax checkpoint", "not a checkpoint"}},
    {"truncated", {"truncated"}},
    // Wherever the byte lands, the checksum or HDF5 must reject the file.
    {"flipped_middle_byte", {"checksum", "corrupt"}},
    // In the values of particles/x.
    {"flipped_payload_byte", {"checksum"}},
    {"newer_format", {"newer"}},
    {"older_format", {"older vibrotriax and is no longer read"}},
    // Two sign bits flipped in particles/vx.
    {"sign_bits_flipped", {"checksum"}},
    // The checksum covers the stored config text, so it is the first check
    // to fail: the message names the checksum (a hash) or the config.
    {"tampered_config", {"checksum", "hash", "config"}},
    // With the checksum recomputed, the config hash must catch it.
    {"tampered_config_resealed", {"config does not match its hash"}},
};

std::vector<BadFileCase> bad_file_cases() {
  std::vector<BadFileCase> cases;
  for (const BadFile& f : kBadFiles)
    for (bool resume : {false, true}) cases.push_back({f, resume});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(CheckpointCliFiles, CheckpointCliBadFile, ::testing::ValuesIn(bad_file_cases()),
                         [](const ::testing::TestParamInfo<BadFileCase>& param_info) {
                           return param_info.param.file.name +
                                  (param_info.param.resume ? "_resume" : "_inspect");
                         });

TEST(CheckpointCliBadFileNewer, MessageSaysNewerAndNamesBothFormats) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  const std::string bad = scratch.file("newer.h5");
  make_bad_file("newer_format", ref.out + "/checkpoints/point-A.h5", bad);
  const CliResult r = run_cli_bounded(scratch, {"inspect", bad}, 60);
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "format 99")) << r;
  EXPECT_TRUE(contains(r.err, "newer")) << r;
}

// A valid checkpoint of another run (another config) cannot continue this
// run's results: results.h5 would hold one config's samples up to the
// checkpoint and another's after it, under the first one's `config`.
// Resume compares the checkpoint's config with the one in DIR/results.h5 and
// refuses (exit 2) rather than continue one run's series with another's.
TEST(CheckpointCliBadFileMismatch, ResumeFromAnotherRunsCheckpointIsRefused) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  // Another run: the same sample to point A, another vibration after it.
  const ReferenceRun& other = amplitude_reference();
  ASSERT_REFERENCE_OK(other);
  const std::string foreign = other.out + "/checkpoints/point-A.h5";
  ASSERT_TRUE(fs::exists(foreign));

  const std::string dir = scratch.file("run");
  copy_run_as_of(ref, ref.point_a_step, dir);
  const std::string results_before = read_file(dir + "/results.h5");
  const CliResult r = run_cli_bounded(
      scratch, {"resume", dir, "--from", foreign, "--threads", "1", "--quiet"}, kRunSeconds);
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "config")) << r;
  EXPECT_TRUE(read_file(dir + "/results.h5") == results_before) << "results.h5 changed";
}

// ===========================================================================
// inspect on good checkpoints.

TEST(CheckpointCliInspect, PrintsTheVerifiedStateOfACheckpoint) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  const Json summary = read_json(ref.out + "/summary.json");
  auto fields = inspect_ok(scratch, ref.out + "/checkpoints/final.h5");
  EXPECT_EQ(fields["stage"], "vibration");
  EXPECT_EQ(fields["step"], summary.at("total_steps").text);
  EXPECT_EQ(fields["particles"], "200");
  EXPECT_EQ(fields["format"], std::string("3 (written by vibrotriax ") + VIBROTRIAX_VERSION + ")");
  EXPECT_TRUE(std::regex_match(fields["config hash"], std::regex("[0-9a-f]{16}")))
      << fields["config hash"];
  EXPECT_TRUE(std::regex_match(fields["checksum"], std::regex("[0-9a-f]{16} \\(verified\\)")))
      << fields["checksum"];
  EXPECT_TRUE(std::regex_match(fields["contacts"], std::regex("[1-9][0-9]* touching pairs.*")))
      << fields["contacts"];
  ASSERT_TRUE(fields.count("time"));
  const double time = std::strtod(fields["time"].c_str(), nullptr);
  EXPECT_NEAR(time, summary.at("total_steps").number() * summary.at("dt").number(), 1e-6);

  auto at_end_of_compaction = inspect_ok(scratch, ref.out + "/checkpoints/end-compaction.h5");
  EXPECT_EQ(std::stoll(at_end_of_compaction["step"]),
            std::stoll(summary.at("stages").at("compaction").at("steps").text));
  EXPECT_EQ(at_end_of_compaction["config hash"], fields["config hash"]);
  EXPECT_NE(at_end_of_compaction["checksum"], fields["checksum"]);
}

// ===========================================================================
// 6. Forks from a saved state.

TEST(CheckpointCliFork, FromPointAWithAnotherAmplitudeEqualsAStandaloneRun) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ReferenceRun& standalone = amplitude_reference();
  ASSERT_REFERENCE_OK(standalone);
  const ScratchDir scratch;
  const std::string point_a = ref.out + "/checkpoints/point-A.h5";
  for (const bool with_config : {false, true}) {
    SCOPED_TRACE(with_config ? "with the config file" : "with the saved config");
    const std::string out = scratch.file(with_config ? "fork_config" : "fork");
    std::vector<std::string> args{"run"};
    if (with_config) args.push_back(kSmallConfig);
    args.insert(args.end(), {"--from-checkpoint", point_a, "--set", "vibration.amplitude=1.2",
                             "--out", out, "--threads", "1", "--quiet"});
    const CliResult r = run_cli_bounded(scratch, args, kRunSeconds);
    ASSERT_EQ(r.code, 0) << r;
    expect_same_summary(standalone.out + "/summary.json", out + "/summary.json");
    // The fork's results.h5 is its own, begun at point A: its row count
    // (run/series_rows) is not the standalone run's.
    expect_same_checkpoint(standalone.out + "/checkpoints/final.h5", out + "/checkpoints/final.h5",
                           {"run/series_rows"});
    expect_series_continues(standalone.out + "/results.h5", out + "/results.h5");
    // The fork's config is the new one.
    const SeriesData series = read_series(out + "/results.h5");
    ASSERT_TRUE(series.config.has_value());
    EXPECT_TRUE(contains(*series.config, "amplitude = 1.2")) << *series.config;
  }
}

TEST(CheckpointCliFork, FromPointARefusesKeysThatCannotChangeAnyMore) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  for (const std::string key : {"particles.count", "shear.axial_strain"}) {
    SCOPED_TRACE(key);
    const std::string value = key == "particles.count" ? "100" : "0.003";
    const std::string out = scratch.file("fork_" + key);
    const CliResult r = run_cli_bounded(
        scratch, {"run", "--from-checkpoint", ref.out + "/checkpoints/point-A.h5", "--set",
                  key + "=" + value, "--out", out, "--threads", "1", "--quiet"},
        kRunSeconds);
    EXPECT_EQ(r.code, 2) << r;
    ASSERT_EQ(lines_of(r.err).size(), 1u) << r;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r;
    EXPECT_TRUE(contains(r.err, key)) << "the message must name the key\n" << r;
    EXPECT_FALSE(has_results(out));
  }
}

// end-compaction.h5 is the state at the end of compaction, before the shear
// begins (next_stage_pending): shear.* can still change there
// (protocol/fork_points.hpp), and the fork equals a run with that shear from the start.
TEST(CheckpointCliFork, FromEndOfCompactionAllowsShearKeys) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  const std::string out = scratch.file("fork");
  const CliResult r = run_cli_bounded(
      scratch, {"run", "--from-checkpoint", ref.out + "/checkpoints/end-compaction.h5", "--set",
                "shear.axial_strain=0.003", "--out", out, "--threads", "1", "--quiet"},
      kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  // The same as a run with that strain from the start.
  const std::string standalone = scratch.file("standalone");
  const CliResult s = run_cli_bounded(
      scratch, {"run", kSmallConfig, "--set", "shear.axial_strain=0.003", "--out", standalone,
                "--threads", "1", "--quiet"},
      kRunSeconds);
  ASSERT_EQ(s.code, 0) << s;
  expect_same_summary(standalone + "/summary.json", out + "/summary.json");
}

// ===========================================================================
// 7. The schedule: --keep, --checkpoint-every forms and bad values.

// The steps of the periodic checkpoints of a schedule every `period` steps:
// its multiples up to the end, except where a stage ended (those get the
// named checkpoint).
std::vector<std::int64_t> scheduled_steps(const ReferenceRun& run, std::int64_t period) {
  std::vector<std::int64_t> steps;
  for (std::int64_t step = period; step <= run.final_step; step += period)
    if (step != run.end_compaction_step && step != run.point_a_step && step != run.final_step)
      steps.push_back(step);
  return steps;
}

TEST(CheckpointCliSchedule, KeepTwoKeepsTheTwoNewestPeriodicAndTheNamedCheckpoints) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  const std::string dir = scratch.file("run");
  const CliResult r =
      run_cli_bounded(scratch, ref.run_args(dir, {"--checkpoint-every", "2000steps", "--keep", "2"}),
                      kRunSeconds);
  ASSERT_EQ(r.code, 0) << r;
  // Every periodic checkpoint of the reference (which kept them all), newest two.
  const auto all = periodic_checkpoints(ref.out);
  ASSERT_GE(all.size(), 3u);
  std::set<std::string> expected{"end-compaction.h5", "point-A.h5", "final.h5"};
  for (auto it = std::prev(all.end(), 2); it != all.end(); ++it)
    expected.insert(it->second.filename().string());
  EXPECT_EQ(checkpoint_names(dir), expected);
  // And the reference's periodic files are those of the schedule.
  std::vector<std::int64_t> steps;
  for (const auto& [step, path] : all) steps.push_back(step);
  EXPECT_EQ(steps, scheduled_steps(ref, 2000));
  expect_same_summary(ref.out + "/summary.json", dir + "/summary.json");
}

TEST(CheckpointCliSchedule, SimulatedTimeScheduleWritesOnMultiplesOfItsPeriod) {
  const ReferenceRun& run = amplitude_reference();
  ASSERT_REFERENCE_OK(run);
  const Json summary = read_json(run.out + "/summary.json");
  const std::int64_t period = std::llround(0.05 / summary.at("dt").number());
  const std::vector<std::int64_t> steps = scheduled_steps(run, period);
  ASSERT_GE(steps.size(), 2u);
  std::set<std::string> expected{"end-compaction.h5", "point-A.h5", "final.h5"};
  for (auto it = std::prev(steps.end(), 2); it != steps.end(); ++it)
    expected.insert("step-" + std::string(12 - std::to_string(*it).size(), '0') +
                    std::to_string(*it) + ".h5");
  EXPECT_EQ(checkpoint_names(run.out), expected) << "period " << period << " steps";
}

TEST(CheckpointCliSchedule, BadCheckpointEveryIsBadInputNamingTheAcceptedForms) {
  const ReferenceRun& ref = small_reference();
  ASSERT_REFERENCE_OK(ref);
  const ScratchDir scratch;
  auto check = [&](const CliResult& r, const std::string& value) {
    EXPECT_EQ(r.code, 2) << r;
    EXPECT_TRUE(contains(r.err, "--checkpoint-every")) << r;
    EXPECT_TRUE(contains(r.err, "'" + value + "'")) << r;
    for (const char* form : {"600s", "10min", "2h", "20000steps", "0.05sim", "never"})
      EXPECT_TRUE(contains(r.err, form)) << "the message must name the form " << form << "\n" << r;
  };
  for (const std::string value : {"5parsecs", "0", "-600", "1.5steps", "steps", "10 min", ""}) {
    SCOPED_TRACE("--checkpoint-every '" + value + "'");
    const std::string out = scratch.file("run_" + std::to_string(std::hash<std::string>{}(value)));
    const CliResult r = run_cli_bounded(
        scratch,
        {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--checkpoint-every", value},
        60);
    check(r, value);
    EXPECT_FALSE(has_results(out)) << "bad input must not write results";
  }
  // resume too, before it touches the run.
  const std::string dir = scratch.file("resume");
  copy_run_as_of(ref, ref.point_a_step, dir);
  const std::string results_before = read_file(dir + "/results.h5");
  const CliResult r = run_cli_bounded(
      scratch, {"resume", dir, "--quiet", "--threads", "1", "--checkpoint-every", "5parsecs"}, 60);
  check(r, "5parsecs");
  EXPECT_TRUE(read_file(dir + "/results.h5") == results_before) << "results.h5 changed";
  EXPECT_FALSE(fs::exists(dir + "/checkpoints/final.h5"));
}

TEST(CheckpointCliSchedule, KeepMustBePositive) {
  const ScratchDir scratch;
  const std::string out = scratch.file("run");
  const CliResult r = run_cli_bounded(
      scratch, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--keep", "0"}, 60);
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "--keep")) << r;
  EXPECT_FALSE(has_results(out));
}

}  // namespace
