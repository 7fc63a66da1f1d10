// `vibrotriax bench --workload reference`: point A prepared once and cached
// (--cache DIR, or $XDG_CACHE_HOME/vibrotriax), a cache file that does not
// load prepared again, and point A taken from a run (--from-checkpoint). On
// configs/small.toml (200 spheres), whose point A takes well under a second.
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench/bench_cache.hpp"
#include "checkpoint/checkpoint.hpp"
#include "cli_test_support.hpp"
#include "config/config.hpp"
#include "engine/neighbor_list.hpp"

namespace {

using namespace vt_cli_test;

constexpr double kSeconds = 120.0;

// A short reference bench of the small config.
std::vector<std::string> bench_args(const std::vector<std::string>& extra) {
  std::vector<std::string> args{"bench",   "--workload", "reference", "--steps", "20",
                                "--warmup", "5",          "--threads", "1"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}
std::vector<std::string> cached_bench_args(const std::string& cache,
                                           const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"--config", kSmallConfig, "--cache", cache};
  args.insert(args.end(), extra.begin(), extra.end());
  return bench_args(args);
}

// The .h5 files of a directory (none if it does not exist).
std::vector<fs::path> h5_files(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".h5") files.push_back(entry.path());
  return files;
}

std::string only_file(const fs::path& dir) {
  const std::vector<fs::path> files = h5_files(dir);
  EXPECT_EQ(files.size(), 1u) << "in " << dir;
  return files.empty() ? std::string() : files.front().string();
}

TEST(BenchCache, WrittenOnFirstUseAndReusedAfter) {
  ScratchDir scratch;
  const std::string cache = scratch.file("cache");
  const CliResult first = run_cli_bounded(scratch, cached_bench_args(cache), kSeconds);
  ASSERT_EQ(first.code, 0) << first;
  const std::string file = only_file(cache);
  ASSERT_FALSE(file.empty());
  EXPECT_EQ(file, vt::point_a_cache_path(cache, vt::load_config(kSmallConfig)));
  EXPECT_TRUE(contains(first.out, "preparing point A")) << first;
  EXPECT_TRUE(contains(first.out, "caching to " + file)) << first;
  EXPECT_FALSE(contains(first.out, "from cache")) << first;
  // No temporary left behind.
  for (const auto& entry : fs::directory_iterator(cache))
    EXPECT_EQ(entry.path().extension(), ".h5") << entry.path();

  const std::string json = scratch.file("second.json");
  const CliResult second =
      run_cli_bounded(scratch, cached_bench_args(cache, {"--json", json}), kSeconds);
  ASSERT_EQ(second.code, 0) << second;
  EXPECT_TRUE(contains(second.out, "point A from cache " + file)) << second;
  EXPECT_FALSE(contains(second.out, "preparing")) << second;
  EXPECT_EQ(h5_files(cache).size(), 1u);
  const Json j = read_json(json);
  EXPECT_EQ(j.at("point_a_source").text, "cache");
  EXPECT_EQ(j.at("point_a_file").text, file);
  EXPECT_EQ(j.at("particles").number(), 200.0);
  EXPECT_EQ(j.at("config_hash").text, vt::config_hash(vt::load_config(kSmallConfig)));
  // The bench writes no output: no such stage in the table or the JSON.
  EXPECT_FALSE(j.at("stages").has("output"));
  EXPECT_TRUE(j.at("stages").has("other"));
  EXPECT_FALSE(contains(second.out, "  output ")) << second;
}

// What a damaged or outdated cache file can look like.
struct Damage {
  const char* name;
  void (*apply)(const std::string& file);
};

void garbage(const std::string& file) { write_file(file, "not a checkpoint at all\n"); }
void truncated(const std::string& file) { fs::resize_file(file, fs::file_size(file) / 2); }
void flipped(const std::string& file) {
  std::string bytes = read_file(file);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x55);
  write_file(file, bytes);
}
// As after a format bump the other way round: a format this binary cannot read.
void other_format(const std::string& file) {
  std::string bytes = read_file(file);
  const std::size_t at = bytes.find("format ");
  ASSERT_NE(at, std::string::npos);
  bytes[at + 7] = '9';
  write_file(file, bytes);
}

class BenchCacheDamaged : public ::testing::TestWithParam<Damage> {};

TEST_P(BenchCacheDamaged, IsPreparedAgainWithANote) {
  ScratchDir scratch("bench_damaged_" + std::string(GetParam().name));
  const std::string cache = scratch.file("cache");
  const CliResult first = run_cli_bounded(scratch, cached_bench_args(cache), kSeconds);
  ASSERT_EQ(first.code, 0) << first;
  const std::string file = only_file(cache);
  ASSERT_FALSE(file.empty());
  GetParam().apply(file);

  const CliResult again = run_cli_bounded(scratch, cached_bench_args(cache), kSeconds);
  ASSERT_EQ(again.code, 0) << again;
  EXPECT_EQ(again.err, "") << again;
  EXPECT_TRUE(contains(again.out, "note: the cached point A is unusable")) << again;
  EXPECT_TRUE(contains(again.out, "preparing point A")) << again;
  EXPECT_TRUE(contains(again.out, "caching to " + file)) << again;
  EXPECT_EQ(only_file(cache), file);

  const CliResult third = run_cli_bounded(scratch, cached_bench_args(cache), kSeconds);
  ASSERT_EQ(third.code, 0) << third;
  EXPECT_TRUE(contains(third.out, "point A from cache " + file)) << third;
  EXPECT_FALSE(contains(third.out, "note:")) << third;
}

INSTANTIATE_TEST_SUITE_P(BenchCache, BenchCacheDamaged,
                         ::testing::Values(Damage{"garbage", garbage},
                                           Damage{"truncated", truncated},
                                           Damage{"flipped", flipped},
                                           Damage{"other_format", other_format}),
                         [](const auto& p) { return std::string(p.param.name); });

// Sets an environment variable for the scope, restoring the old value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_, old_->c_str(), 1);
    else
      ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(BenchCache, DefaultsToXdgCacheHome) {
  ScratchDir scratch;
  const std::string xdg = scratch.file("xdg");
  ScopedEnv env("XDG_CACHE_HOME", xdg);
  EXPECT_EQ(vt::default_bench_cache_dir(), (fs::path(xdg) / "vibrotriax").string());
  const CliResult r = run_cli_bounded(scratch, bench_args({"--config", kSmallConfig}), kSeconds);
  ASSERT_EQ(r.code, 0) << r;
  const std::string file = only_file(fs::path(xdg) / "vibrotriax");
  EXPECT_TRUE(contains(r.out, "caching to " + file)) << r;
}

TEST(BenchCache, DefaultConfigIsPaperToml) {
  // The cache of `bench --workload reference` and of `--config configs/paper.toml`
  // is the same file.
  EXPECT_EQ(vt::config_hash(vt::Config{}),
            vt::config_hash(vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/paper.toml")));
}

TEST(BenchCache, AnotherConfigIsNotTakenFromTheCache) {
  ScratchDir scratch;
  const std::string cache = scratch.file("cache");
  const vt::Config small = vt::load_config(kSmallConfig);
  vt::Config other = small;
  other.random.seed = 2;
  const vt::PointAState state = vt::run_to_point_a(small);
  EXPECT_TRUE(vt::is_point_a(state.protocol));
  // Put where `other` would be cached: the file's config is what counts.
  const std::string path = vt::point_a_cache_path(cache, other);
  vt::write_point_a_cache(path, small, state);
  vt::PointAState loaded;
  std::string why;
  EXPECT_FALSE(vt::load_cached_point_a(path, other, loaded, why));
  EXPECT_TRUE(contains(why, "another config")) << why;
  ASSERT_TRUE(vt::load_cached_point_a(path, small, loaded, why)) << why;
  EXPECT_EQ(loaded.sim.step, state.sim.step);
  EXPECT_EQ(loaded.sim.particles.x, state.sim.particles.x);
}

TEST(BenchCache, UnwritableCacheOnlyCostsTheCache) {
  ScratchDir scratch;
  // A file where the directory should be: nothing can be created in it.
  const std::string cache = scratch.file("cache");
  write_file(cache, "a file, not a directory\n");
  const CliResult r = run_cli_bounded(scratch, cached_bench_args(cache), kSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, "note: point A not cached")) << r;
  EXPECT_TRUE(contains(r.out, "particle-steps/s")) << r;
}

// A run of the small config, with its stage-end checkpoints; made once per
// test process.
struct SmallRun {
  std::unique_ptr<ScratchDir> scratch;
  std::string dir;
  CliResult result;
};
const SmallRun& small_run() {
  static const std::unique_ptr<SmallRun> run = [] {
    auto r = std::make_unique<SmallRun>();
    r->scratch = std::make_unique<ScratchDir>("bench_small_run");
    r->dir = r->scratch->file("run");
    r->result = run_cli_bounded(
        *r->scratch, {"run", kSmallConfig, "--out", r->dir, "--threads", "1", "--quiet"},
        kSeconds);
    return r;
  }();
  return *run;
}

TEST(BenchFromCheckpoint, TakesPointAOfARunDirectoryOrFile) {
  const SmallRun& run = small_run();
  ASSERT_EQ(run.result.code, 0) << run.result;
  const std::string point_a = (fs::path(run.dir) / "checkpoints" / "point-A.h5").string();
  ScratchDir scratch;
  for (const std::string& given :
       {run.dir, (fs::path(run.dir) / "checkpoints").string(), point_a}) {
    const std::string json = scratch.file("bench.json");
    const CliResult r =
        run_cli_bounded(scratch, bench_args({"--from-checkpoint", given, "--json", json}),
                        kSeconds);
    ASSERT_EQ(r.code, 0) << given << "\n" << r;
    EXPECT_TRUE(contains(r.out, "point A from checkpoint " + point_a)) << r;
    EXPECT_FALSE(contains(r.out, "preparing")) << r;
    const Json j = read_json(json);
    EXPECT_EQ(j.at("point_a_source").text, "checkpoint");
    EXPECT_EQ(j.at("point_a_file").text, point_a);
    EXPECT_EQ(j.at("particles").number(), 200.0);
  }
}

TEST(BenchFromCheckpoint, OtherStatesAreExitTwoNamingTheFile) {
  const SmallRun& run = small_run();
  ASSERT_EQ(run.result.code, 0) << run.result;
  ScratchDir scratch;
  for (const char* name : {"end-compaction.h5", "final.h5"}) {
    const std::string file = (fs::path(run.dir) / "checkpoints" / name).string();
    ASSERT_TRUE(fs::exists(file)) << file;
    const CliResult r = run_cli_bounded(scratch, bench_args({"--from-checkpoint", file}), kSeconds);
    EXPECT_EQ(r.code, 2) << r;
    EXPECT_TRUE(contains(r.err, file + ": not a point-A state")) << r;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << r;
  }
  // A directory without a point-A checkpoint, a missing file, a corrupt one.
  const std::string empty_dir = scratch.file("empty");
  fs::create_directories(empty_dir);
  const std::string corrupt = scratch.file("corrupt.h5");
  write_file(corrupt, "garbage\n");
  for (const std::string& given : {empty_dir, scratch.file("missing.h5"), corrupt}) {
    const CliResult r =
        run_cli_bounded(scratch, bench_args({"--from-checkpoint", given}), kSeconds);
    EXPECT_EQ(r.code, 2) << given << "\n" << r;
    EXPECT_TRUE(contains(r.err, given)) << r;
  }
}

TEST(BenchOptions, ReferenceOptionsAreRefusedElsewhere) {
  ScratchDir scratch;
  const std::vector<std::vector<std::string>> refused = {
      {"bench", "--from-checkpoint", "x.h5"},
      {"bench", "--config", kSmallConfig},
      {"bench", "--cache", scratch.file("cache")},
      {"bench", "--workload", "reference", "--from-checkpoint", "x.h5", "--config", kSmallConfig},
      {"bench", "--workload", "reference", "--from-checkpoint", "x.h5", "--cache", "c"},
      {"bench", "--workload", "reference", "--config", scratch.file("missing.toml"), "--cache",
       scratch.file("cache")},
  };
  for (const auto& args : refused) {
    const CliResult r = run_cli_bounded(scratch, args, kSeconds);
    EXPECT_EQ(r.code, 2) << r;
  }
  EXPECT_FALSE(fs::exists(scratch.file("cache")));
}

TEST(BenchOptions, LatticeTableHasNoOutputRow) {
  ScratchDir scratch;
  const CliResult r = run_cli_bounded(
      scratch, {"bench", "--particles", "27", "--steps", "10", "--warmup", "2", "--threads", "1"},
      kSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, "contact kernel")) << r;
  EXPECT_FALSE(contains(r.out, "  output ")) << r;
}

// --set times another law on the same lattice, named in the report; a bad
// value is bad input naming its key; a checkpoint brings its own config.
TEST(BenchOptions, SetTimesAnotherContactLaw) {
  ScratchDir scratch;
  const std::vector<std::string> lattice{"bench", "--particles", "27", "--steps", "10",
                                         "--warmup", "2", "--threads", "1"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = lattice;
    args.insert(args.end(), extra.begin(), extra.end());
    return run_cli_bounded(scratch, args, kSeconds);
  };
  const CliResult hertz = with({"--set", "particles.contact_law=hertz_mindlin", "--set",
                                "particles.rolling_friction=0.1"});
  ASSERT_EQ(hertz.code, 0) << hertz;
  EXPECT_TRUE(contains(hertz.out, "particles.contact_law=hertz_mindlin, "
                                  "particles.rolling_friction=0.1)"))
      << hertz;
  const CliResult bad = with({"--set", "particles.restitution=2"});
  EXPECT_EQ(bad.code, 2) << bad;
  EXPECT_TRUE(contains(bad.err, "particles.restitution")) << bad;
  const CliResult refused = run_cli_bounded(
      scratch, {"bench", "--workload", "reference", "--from-checkpoint", "x.h5", "--set",
                "particles.rolling_friction=0.1"},
      kSeconds);
  EXPECT_EQ(refused.code, 2) << refused;
}

// With a team, the step is one parallel region; the bench reports its
// barriers (three a step, a rebuild adds vt::Simulation::kBarriersPerRebuild)
// and the share of the step spent on one thread. Two threads: the shares are
// what a user of a bigger machine would read. One thread runs the step
// outside any region, with no barrier (each costs a syscall in libgomp).
TEST(BenchOptions, ReportsBarriersAndSerialFraction) {
  ScratchDir scratch;
  const std::string json = scratch.file("bench.json");
  const CliResult r = run_cli_bounded(scratch,
                                      {"bench", "--particles", "1000", "--steps", "50", "--warmup",
                                       "2", "--threads", "2", "--json", json},
                                      kSeconds);
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, "1.00 parallel regions and 3.00 barriers per step")) << r;
  const Json j = read_json(json);
  EXPECT_EQ(j.at("threads").number(), 2.0);
  EXPECT_EQ(j.at("parallel_regions_per_step").number(), 1.0);
  const double rebuilds = j.at("neighbor_rebuilds").number();
  EXPECT_EQ(j.at("barriers_per_step").number(),
            3.0 + vt::Simulation::kBarriersPerRebuild * rebuilds / 50.0);
  // The walls are fixed here, but their servo step and the sums still run
  // on one thread: a small, nonzero share.
  const double serial = j.at("serial_fraction").number();
  EXPECT_GT(serial, 0.0);
  EXPECT_LT(serial, 0.2);

  const CliResult one = run_cli_bounded(scratch,
                                        {"bench", "--particles", "1000", "--steps", "50",
                                         "--warmup", "2", "--threads", "1", "--json", json},
                                        kSeconds);
  ASSERT_EQ(one.code, 0) << one;
  EXPECT_TRUE(contains(one.out, "0.00 parallel regions and 0.00 barriers per step")) << one;
  EXPECT_EQ(read_json(json).at("barriers_per_step").number(), 0.0);
}

// --shuffle stores the lattice in random order and --reorder-every sets the
// renumbering: the workload the reordering table of perf/run.sh times. The
// physics must not notice: still exactly 6 contacts per particle either way.
TEST(BenchOptions, ShuffledLatticeWithAndWithoutRenumbering) {
  ScratchDir scratch;
  for (const std::string every : {"20", "0"}) {
    const std::string json = scratch.file("bench-" + every + ".json");
    const CliResult r = run_cli_bounded(
        scratch, {"bench", "--particles", "1000", "--steps", "5", "--warmup", "2", "--threads",
                  "1", "--shuffle", "--reorder-every", every, "--json", json},
        kSeconds);
    ASSERT_EQ(r.code, 0) << r;
    EXPECT_TRUE(contains(r.out, "stored in random order")) << r;
    EXPECT_TRUE(contains(r.out, every == "0" ? "never renumbered" : "every 20 builds")) << r;
    EXPECT_TRUE(contains(r.out, "6.00 per particle")) << r;
    const Json j = read_json(json);
    EXPECT_TRUE(j.at("shuffled").boolean);
    EXPECT_EQ(j.at("reorder_every").number(), std::stod(every));
  }
  const CliResult refused = run_cli_bounded(
      scratch, {"bench", "--workload", "reference", "--shuffle", "--steps", "1"}, kSeconds);
  EXPECT_EQ(refused.code, 2) << refused;
  EXPECT_TRUE(contains(refused.err, "--shuffle")) << refused;
}

}  // namespace
