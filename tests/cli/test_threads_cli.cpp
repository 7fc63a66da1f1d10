// The threads of the real binary (issue: a run that shares its cores): the
// count it takes from what the process may use (taskset, OMP_NUM_THREADS,
// SLURM_CPUS_PER_TASK) and says where it came from; the waiting policy it
// sets before libgomp starts unless the user set one (libgomp's own
// OMP_DISPLAY_ENV shows what it read); and results that do not depend on
// either.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "base/thread_budget.hpp"
#include "bits.hpp"
#include "cli_test_support.hpp"

namespace {

using namespace vt_cli_test;

// The value after `label` on its line of `info`'s output.
std::string info_line(const CliResult& r, const std::string& label) {
  for (const std::string& line : lines_of(r.out))
    if (line.rfind(label, 0) == 0) return line.substr(line.find_first_not_of(' ', label.size()));
  return "";
}

TEST(CliThreads, TheCountFollowsWhatTheProcessMayUseAndSaysWhy) {
  const ScratchDir dir;
  const CliResult pinned = run_cli(dir, {"info"}, "taskset -c 0");
  ASSERT_EQ(pinned.code, 0) << pinned;
  EXPECT_EQ(info_line(pinned, "threads"), "1 (the affinity mask (1 CPU))") << pinned;
  const CliResult told = run_cli(dir, {"info"}, "env OMP_NUM_THREADS=3");
  EXPECT_EQ(info_line(told, "threads"), "3 (OMP_NUM_THREADS=3)") << told;
  const CliResult slurm = run_cli(dir, {"info"}, "env SLURM_CPUS_PER_TASK=1");
  EXPECT_EQ(info_line(slurm, "threads"), vt::affinity_cpus() > 1
                                             ? "1 (SLURM_CPUS_PER_TASK=1)"
                                             : "1 (the affinity mask (1 CPU))")
      << slurm;
  // And a run takes the same count, in its banner and its summary.
  const std::string out = dir.file("run");
  const CliResult run = run_cli(dir, {"run", kSmallConfig, "--out", out, "--set",
                                      "vibration.enabled=false"},
                                "taskset -c 0");
  ASSERT_EQ(run.code, 0) << run;
  EXPECT_TRUE(contains(run.out, "threads: 1 (the affinity mask (1 CPU))")) << run;
  const Json summary = read_json(out + "/summary.json");
  EXPECT_EQ(summary.at("threads").number(), 1.0);
  EXPECT_EQ(summary.at("host").at("threads_source").text, "the affinity mask (1 CPU)");
}

TEST(CliThreads, TheWaitingPolicyIsSetBeforeLibgompStartsUnlessTheUserSetOne) {
  const ScratchDir dir;
  // This test's own process was started with the policy set (its main is
  // the CLI's), so the variables are cleared for each case here.
  const std::string clean = "env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT -u VIBROTRIAX_WAIT_POLICY ";
  // libgomp prints what it read as it loads (OMP_DISPLAY_ENV): our spin count.
  const CliResult ours = run_cli(dir, {"info"}, clean + "OMP_DISPLAY_ENV=verbose");
  ASSERT_EQ(ours.code, 0) << ours;
  EXPECT_EQ(info_line(ours, "waiting"), "spin 1000 then sleep (vibrotriax's default)") << ours;
  EXPECT_TRUE(contains(ours.err, "GOMP_SPINCOUNT = '1000'")) << ours;
  // The user's word wins, whichever variable.
  const CliResult passive =
      run_cli(dir, {"info"}, clean + "OMP_WAIT_POLICY=passive OMP_DISPLAY_ENV=verbose");
  EXPECT_EQ(info_line(passive, "waiting"), "OMP_WAIT_POLICY=passive (the environment)") << passive;
  EXPECT_TRUE(contains(passive.err, "OMP_WAIT_POLICY = 'PASSIVE'")) << passive;
  EXPECT_FALSE(contains(passive.err, "GOMP_SPINCOUNT = '1000'")) << passive;
  const CliResult spin = run_cli(dir, {"info"}, clean + "GOMP_SPINCOUNT=123");
  EXPECT_EQ(info_line(spin, "waiting"), "GOMP_SPINCOUNT=123 (the environment)") << spin;
}

// The same run with the default (tuned) threads, a fixed count and another
// waiting policy: the same bits, whatever the machine made of the time.
TEST(CliThreads, ResultsAreTheSameWhateverTheCountAndThePolicy) {
  const ScratchDir dir;
  const std::vector<std::string> small = {"run", kSmallConfig, "--quiet"};
  auto run = [&](const std::string& name, const std::string& prefix,
                 const std::vector<std::string>& extra) {
    std::vector<std::string> args = small;
    args.insert(args.end(), {"--out", dir.file(name)});
    args.insert(args.end(), extra.begin(), extra.end());
    const CliResult r = run_cli(dir, args, prefix);
    EXPECT_EQ(r.code, 0) << r;
    return read_series(dir.file(name) + "/results.h5");
  };
  const SeriesData tuned = run("tuned", "", {});
  const SeriesData one = run("one", "", {"--threads", "1"});
  const SeriesData passive = run("passive", "env OMP_WAIT_POLICY=passive", {"--threads", "3"});
  ASSERT_FALSE(tuned.columns.empty());
  for (const auto& [name, values] : one.columns) {
    EXPECT_TRUE(vt_test::same_bits(values, tuned.columns.at(name))) << name;
    EXPECT_TRUE(vt_test::same_bits(values, passive.columns.at(name))) << name;
  }
}

}  // namespace
