// The sandboxed checkpoint reader (src/checkpoint/checkpoint_sandbox.hpp) with the real
// binary as its child: the state it hands back is the in-process reader's,
// bit for bit, and every command that reads a checkpoint reads it through
// the sandbox (with the child made to crash by its test hook, each one
// reports the reader's crash, naming the file).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "checkpoint/checkpoint.hpp"
#include "cli_test_support.hpp"
#include "config/config.hpp"
#include "h5_contents.hpp"
#include "protocol/protocol.hpp"
#include "setup/specimen.hpp"

namespace {

using namespace vt_cli_test;

// Reads through the CLI's sandbox for the scope, then in-process again.
class SandboxedReading {
 public:
  SandboxedReading() { vt::use_checkpoint_reader(kCli); }
  ~SandboxedReading() { vt::use_checkpoint_reader(""); }
  SandboxedReading(const SandboxedReading&) = delete;
  SandboxedReading& operator=(const SandboxedReading&) = delete;
};

// Every dataset (raw bytes in the stored type) and every root attribute of
// two files equal.
void expect_same_contents(const std::string& expected_path, const std::string& got_path) {
  SCOPED_TRACE(got_path + " against " + expected_path);
  const H5Contents expected = read_h5_contents(expected_path);
  const H5Contents got = read_h5_contents(got_path);
  EXPECT_GT(expected.bytes.size(), 100u);
  EXPECT_EQ(got.shapes, expected.shapes);
  for (const auto& [name, data] : expected.bytes) {
    const auto it = got.bytes.find(name);
    EXPECT_TRUE(it != got.bytes.end() && it->second == data) << name << " differs";
  }
  EXPECT_EQ(got.root_attributes, expected.root_attributes);
}

TEST(CheckpointSandbox, TheStateThroughTheSandboxIsTheInProcessOneBitForBit) {
  const ScratchDir scratch;
  // Mid-shear (friction on, tangential forces and dashpots set), with a
  // stage record and the ledger.
  const vt::Config config = vt::load_config(kSmallConfig);
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  while (sim.step < 12000) protocol.advance();
  vt::RunRecord record;
  record.stages.push_back({"compaction", 9441, 0.15, 0.3, {}});
  record.series_rows = 42;
  const std::string original = scratch.file("original.h5");
  vt::write_checkpoint(original, config, sim, protocol.state, record);

  const vt::Checkpoint in_process = vt::read_checkpoint(original);
  const vt::CheckpointInfo in_process_info = vt::inspect_checkpoint(original);
  vt::Checkpoint sandboxed;
  vt::CheckpointInfo sandboxed_info;
  {
    const SandboxedReading through_the_cli;
    sandboxed = vt::read_checkpoint(original);
    sandboxed_info = vt::inspect_checkpoint(original);
  }
  // Written back, each state is the original file, dataset for dataset
  // (every field of the schema, the derived forces recomputed from it).
  for (const auto& [name, c] : {std::pair{"in-process", &in_process}, {"sandboxed", &sandboxed}}) {
    const std::string again = scratch.file(std::string(name) + ".h5");
    vt::write_checkpoint(again, c->config, c->sim, c->protocol, c->record);
    expect_same_contents(original, again);
  }
  // What the file does not hold: the shared constants, the density, the
  // neighbour list's derived rounding.
  EXPECT_EQ(sandboxed.config, in_process.config);
  ASSERT_TRUE(sandboxed.sim.pairs.alike.has_value());
  ASSERT_TRUE(in_process.sim.pairs.alike.has_value());
  EXPECT_EQ(sandboxed.sim.pairs.alike->kn, in_process.sim.pairs.alike->kn);
  EXPECT_EQ(sandboxed.sim.pairs.alike->cn, in_process.sim.pairs.alike->cn);
  EXPECT_EQ(sandboxed.sim.wall_contacts.alike->kn, in_process.sim.wall_contacts.alike->kn);
  EXPECT_TRUE(sandboxed.sim.pairs.kn.empty());
  EXPECT_EQ(sandboxed.sim.pairs.dashpot.size(), in_process.sim.pairs.dashpot.size());
  EXPECT_EQ(sandboxed.sim.particles.density, in_process.sim.particles.density);
  EXPECT_EQ(sandboxed.sim.neighbors.last_build().rounding,
            in_process.sim.neighbors.last_build().rounding);
  EXPECT_EQ(sandboxed.record.stages[0].name, "compaction");
  EXPECT_EQ(sandboxed_info.checksum, in_process_info.checksum);
  EXPECT_EQ(sandboxed_info.contacts, in_process_info.contacts);
  EXPECT_EQ(sandboxed_info.file_bytes, in_process_info.file_bytes);
  EXPECT_EQ(sandboxed_info.stage, "shear");
  EXPECT_EQ(sandboxed_info.format_version, 3);
}

// The reader child crashes whatever the file: every command that reads a
// checkpoint must say so (exit 2 or a refused cache), naming the file.
class CheckpointSandboxCommands : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    run_ = new ScratchDir("sandbox_commands_run");
    const CliResult r = run_cli(*run_, {"run", kSmallConfig, "--out", run_->file("run"),
                                        "--quiet", "--threads", "1"});
    ASSERT_EQ(r.code, 0) << r;
  }
  static void TearDownTestSuite() {
    delete run_;
    run_ = nullptr;
  }
  void SetUp() override { ::setenv("VT_READER_SELF_TEST", "segv", 1); }
  void TearDown() override { ::unsetenv("VT_READER_SELF_TEST"); }

  static std::string point_a() { return run_->file("run/checkpoints/point-A.h5"); }
  static std::string crashed(const std::string& file) {
    return file + ": the checkpoint reader crashed (SIGSEGV)";
  }
  static void expect_refused(const CliResult& r, const std::string& file) {
    EXPECT_EQ(r.code, 2) << r;
    EXPECT_TRUE(contains(r.err, crashed(file))) << r;
  }

  const ScratchDir scratch_;
  static ScratchDir* run_;
};

ScratchDir* CheckpointSandboxCommands::run_ = nullptr;

TEST_F(CheckpointSandboxCommands, Inspect) {
  expect_refused(run_cli_bounded(scratch_, {"inspect", point_a()}), point_a());
}

TEST_F(CheckpointSandboxCommands, ResumeFrom) {
  expect_refused(run_cli_bounded(scratch_, {"resume", run_->file("run"), "--from", point_a(),
                                            "--quiet", "--threads", "1"}),
                 point_a());
}

TEST_F(CheckpointSandboxCommands, ResumeSkipsEveryCheckpointOfTheDirectory) {
  const CliResult r =
      run_cli_bounded(scratch_, {"resume", run_->file("run"), "--quiet", "--threads", "1"});
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "skipping " + crashed(point_a()))) << r;
  EXPECT_TRUE(contains(r.err, "no valid checkpoint to resume from")) << r;
}

TEST_F(CheckpointSandboxCommands, RunFromCheckpoint) {
  expect_refused(run_cli_bounded(scratch_, {"run", "--from-checkpoint", point_a(), "--out",
                                            scratch_.file("fork"), "--quiet"}),
                 point_a());
  EXPECT_FALSE(has_results(scratch_.file("fork")));
}

TEST_F(CheckpointSandboxCommands, BenchFromCheckpoint) {
  expect_refused(run_cli_bounded(scratch_, {"bench", "--workload", "reference", "--from-checkpoint",
                                            run_->file("run"), "--steps", "5", "--threads", "1"}),
                 point_a());
}

TEST_F(CheckpointSandboxCommands, BenchCacheIsPreparedAgain) {
  const std::string cache = scratch_.file("cache");
  const std::vector<std::string> bench = {"bench",   "--workload", "reference", "--config",
                                          kSmallConfig, "--cache", cache,     "--steps",
                                          "5",       "--warmup",   "1",         "--threads", "1"};
  ::unsetenv("VT_READER_SELF_TEST");
  ASSERT_EQ(run_cli_bounded(scratch_, bench).code, 0);  // fills the cache
  ::setenv("VT_READER_SELF_TEST", "segv", 1);
  const CliResult r = run_cli_bounded(scratch_, bench);
  EXPECT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, "the cached point A is unusable")) << r;
  EXPECT_TRUE(contains(r.out, "the checkpoint reader crashed (SIGSEGV)")) << r;
}

TEST_F(CheckpointSandboxCommands, SweepCase) {
  const std::string sweep = scratch_.file("sweep.toml");
  write_file(sweep, "[sweep]\nbase = \"" + kSmallConfig +
                        "\"\nvary = \"amplitude\"\namplitudes = [0.3]\nfrequency = 125.0\n"
                        "seeds = [1]\n");
  const CliResult r = run_cli_bounded(scratch_, {"sweep", sweep, "--out", scratch_.file("out"),
                                                 "--case", "0", "--quiet", "--threads", "1"});
  EXPECT_NE(r.code, 0) << r;
  EXPECT_TRUE(contains(r.err, "point-A.h5: the checkpoint reader crashed (SIGSEGV)")) << r;
}

}  // namespace
