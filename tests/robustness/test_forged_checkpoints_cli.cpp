// Forged checkpoints through the real command line. The HDF5 part of a real
// checkpoint is mutated anywhere, its metadata above all (HDF5 1.10.8's
// parser crashes on some such files, allocates absurdly or loops), and the
// header resealed so that the checksum passes; then `vibrotriax inspect`.
// The CLI parses checkpoints in its sandboxed reader (src/checkpoint/checkpoint_sandbox.hpp),
// so whatever a file does to HDF5, the CLI itself must end on its own: exit
// 0 (a consistent state) or 2 with one error line naming the file; never a
// signal, never a hang.
//
// And the sandbox's limits, each through the reader's test hook
// (VT_READER_SELF_TEST, honoured by the child only): a crash, a loop, an
// allocation past the memory limit, a forbidden system call and a garbled
// answer each end in exit 2 naming the file and what happened.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "checkpoint_forgery.hpp"
#include "cli_test_support.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define VT_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VT_TEST_SANITIZED 1
#endif
#endif
#ifndef VT_TEST_SANITIZED
#define VT_TEST_SANITIZED 0
#endif

namespace {

using namespace vt_cli_test;
using namespace vt_forgery;

// The reader's CPU time limit in these tests: a forged file that makes
// HDF5 loop costs this much, not the default 10 s.
constexpr const char* kReaderSeconds = "2";
// Bound on one CLI call: far above the reader's limits, so that a CLI that
// hangs is told apart from a reader that was stopped.
constexpr double kCallSeconds = 60.0;

// Sets an environment variable for the scope (the CLI inherits it).
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) { ::setenv(name, value, 1); }
  ~ScopedEnv() { ::unsetenv(name_); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
};

// The bytes of the HDF5 part that are not dataset values: object headers,
// B-trees, heaps, the superblock. Mutations there reach HDF5's parser.
std::vector<std::pair<std::size_t, std::size_t>> metadata_ranges(const std::string& bytes,
                                                                 std::vector<RawData> raw) {
  std::sort(raw.begin(), raw.end(),
            [](const RawData& a, const RawData& b) { return a.offset < b.offset; });
  std::vector<std::pair<std::size_t, std::size_t>> ranges;
  std::size_t at = kHeaderBytes;
  for (const RawData& d : raw) {
    if (d.offset > at) ranges.emplace_back(at, d.offset);
    at = std::max(at, d.offset + d.bytes);
  }
  if (at < bytes.size()) ranges.emplace_back(at, bytes.size());
  return ranges;
}

std::size_t pick_offset(Rng& rng, const std::vector<std::pair<std::size_t, std::size_t>>& ranges) {
  std::size_t total = 0;
  for (const auto& [from, to] : ranges) total += to - from;
  std::size_t k = rng.below(total);
  for (const auto& [from, to] : ranges) {
    if (k < to - from) return from + k;
    k -= to - from;
  }
  return ranges.back().first;
}

// One forged file: a few changes, mostly in the metadata, then resealed.
std::string forge(Rng& rng, const std::string& base,
                  const std::vector<std::pair<std::size_t, std::size_t>>& metadata) {
  std::string bytes = base;
  const auto at = [&] {
    return rng.chance(80) ? pick_offset(rng, metadata)
                          : kHeaderBytes + rng.below(bytes.size() - kHeaderBytes);
  };
  for (std::size_t changes = 1 + rng.below(3); changes > 0; --changes) {
    const std::size_t where = at();
    const std::size_t room = bytes.size() - where;
    switch (rng.below(4)) {
      case 0:
        flip_bits(rng, bytes, where, std::min(bytes.size(), where + 8),
                  1 + static_cast<int>(rng.below(4)));
        break;
      case 1: {  // a byte or a word of an address, a size, a count
        const std::vector<std::uint64_t> values = {0, 1, 0xff, 0x7f, 0x80, 0xffffffffull,
                                                   ~0ull, 1ull << 40, rng.next()};
        const std::uint64_t v = rng.pick(values);
        const std::size_t n = std::min<std::size_t>({room, 8, 1 + rng.below(8)});
        bytes.replace(where, n, reinterpret_cast<const char*>(&v), n);
        break;
      }
      case 2: {
        const std::size_t n = std::min(room, 1 + rng.below(64));
        bytes.replace(where, n, random_bytes(rng, n));
        break;
      }
      default: {
        const std::size_t n = std::min(room, 1 + rng.below(256));
        bytes.replace(where, n, std::string(n, '\0'));
      }
    }
  }
  reseal(bytes, 3);
  return bytes;
}

// What the reader's message says happened to it, for the tally.
std::string reader_outcome(const CliResult& r) {
  for (const char* what : {"crashed (SIGSEGV)", "crashed (SIGABRT)", "crashed (SIGBUS)",
                           "crashed", "stopped by its sandbox", "exceeded its memory limit",
                           "did not finish", "answer is malformed"})
    if (contains(r.err, what)) return std::string("reader ") + what;
  return r.code == 0 ? "read (consistent state)" : "refused (CheckpointError)";
}

// 500 take about 55 s on the 2-core machine (two process starts each; a
// file that makes HDF5 loop costs the reader's 2 s); VT_FORGED_CLI_CASES
// for more.
int forged_case_count() {
  const char* text = std::getenv("VT_FORGED_CLI_CASES");
  return text != nullptr && *text != '\0' ? std::max(1, std::atoi(text)) : 500;
}

}  // namespace

TEST(RobustnessForgedCli, InspectNeverCrashesNorHangsOnForgedCheckpoints) {
  if (VT_TEST_SANITIZED)
    GTEST_SKIP() << "the reader child is instrumented too: HDF5's crashes on forged files would "
                    "be sanitizer reports; the Release suite runs this test";
  const ScratchDir scratch;
  const std::string base = write_base_checkpoint(scratch.file("base.h5"));
  const auto metadata = metadata_ranges(base, raw_datasets(scratch.file("base.h5")));
  ASSERT_FALSE(metadata.empty());
  const ScopedEnv seconds("VT_CHECKPOINT_READER_SECONDS", kReaderSeconds);
  const int cases = forged_case_count();
  Rng rng(0xf02e6ed2026ull);
  int parent_crashes = 0, hangs = 0, other_exits = 0, bad_messages = 0;
  std::map<std::string, int> outcomes;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < cases; ++i) {
    const std::string path = scratch.file("forged-" + std::to_string(i) + ".h5");
    write_file(path, forge(rng, base, metadata));
    const CliResult r = run_cli_bounded(scratch, {"inspect", path}, kCallSeconds);
    const std::string label = "case " + std::to_string(i);
    if (r.timed_out) {
      ++hangs;
      ADD_FAILURE() << label << ": inspect hung\n" << r;
    } else if (r.signal != 0) {
      ++parent_crashes;
      ADD_FAILURE() << label << ": inspect crashed\n" << r;
    } else if (r.code != 0 && r.code != 2) {
      ++other_exits;
      ADD_FAILURE() << label << ": exit " << r.code << "\n" << r;
    } else if (r.code == 2 && (lines_of(r.err).size() != 1 || !r.err.starts_with("error: ") ||
                               !contains(r.err, path))) {
      ++bad_messages;
      ADD_FAILURE() << label << ": not one error line naming the file\n" << r;
    }
    ++outcomes[reader_outcome(r)];
    fs::remove(path);
  }
  const double seconds_taken =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(parent_crashes, 0);
  EXPECT_EQ(hangs, 0);
  EXPECT_EQ(other_exits, 0);
  EXPECT_EQ(bad_messages, 0);
  std::printf("[ forged cli ] %d forged checkpoints through `vibrotriax inspect` in %.1f s: "
              "%d parent crashes, %d hangs\n",
              cases, seconds_taken, parent_crashes, hangs);
  for (const auto& [outcome, n] : outcomes) std::printf("[ forged cli ]   %-40s %4d\n", outcome.c_str(), n);
}

// ---------------------------------------------------------------------------
// The sandbox's limits, through the reader's test hook.

class RobustnessReaderSandbox : public ::testing::Test {
 protected:
  // `vibrotriax inspect` of a good checkpoint with the hook set to `test`.
  CliResult inspect_with(const std::string& test) {
    const ScopedEnv hook("VT_READER_SELF_TEST", test.c_str());
    const ScopedEnv seconds("VT_CHECKPOINT_READER_SECONDS", kReaderSeconds);
    const auto start = std::chrono::steady_clock::now();
    CliResult r = run_cli_bounded(scratch_, {"inspect", good_}, kCallSeconds);
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }
  // Exit 2, no signal, one error line naming the file and saying `what`.
  void expect_refused(const CliResult& r, const std::string& what) const {
    ASSERT_FALSE(r.timed_out) << r;
    EXPECT_EQ(r.signal, 0) << r;
    EXPECT_EQ(r.code, 2) << r;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << r;
    EXPECT_TRUE(r.err.starts_with("error: " + good_ + ": the checkpoint reader")) << r;
    EXPECT_TRUE(contains(r.err, what)) << "expected '" << what << "'\n" << r;
  }
  static void SetUpTestSuite() {
    files_ = new ScratchDir("reader_sandbox");
    write_base_checkpoint(files_->file("good.h5"));
  }
  static void TearDownTestSuite() {
    delete files_;
    files_ = nullptr;
  }

  static ScratchDir* files_;
  ScratchDir scratch_;
  std::string good_ = files_->file("good.h5");
  double seconds_ = 0.0;
};

ScratchDir* RobustnessReaderSandbox::files_ = nullptr;

TEST_F(RobustnessReaderSandbox, WithoutTheHookTheFileReads) {
  const CliResult r = inspect_with("");
  EXPECT_EQ(r.code, 0) << r;
  EXPECT_TRUE(contains(r.out, "particles      40")) << r;
}

TEST_F(RobustnessReaderSandbox, ACrashIsExitTwoNamingTheSignal) {
  expect_refused(inspect_with("segv"), "crashed (SIGSEGV)");
}

TEST_F(RobustnessReaderSandbox, ALoopIsStoppedByTheCpuTimeLimit) {
  expect_refused(inspect_with("hang"), "did not finish within");
  // 2 s of CPU time (SIGXCPU), or the 5 s deadline on a loaded machine.
  EXPECT_LT(seconds_, 20.0);
  EXPECT_GT(seconds_, 1.5);
}

TEST_F(RobustnessReaderSandbox, AnAllocationPastTheMemoryLimitFails) {
  if (VT_TEST_SANITIZED) GTEST_SKIP() << "no RLIMIT_AS under AddressSanitizer";
  expect_refused(inspect_with("alloc"), "exceeded its memory limit (256 MiB)");
}

TEST_F(RobustnessReaderSandbox, OpeningAFileAfterTheFilterIsKilledBySigsys) {
  if (VT_TEST_SANITIZED) GTEST_SKIP() << "no seccomp filter under AddressSanitizer";
  expect_refused(inspect_with("open"), "stopped by its sandbox (SIGSYS");
}

TEST_F(RobustnessReaderSandbox, AnAnswerClaimingMoreThanTheFileHoldsIsRefused) {
  expect_refused(inspect_with("garbage"), "more than the file holds");
}
