// What a process may use (base/thread_budget.hpp): the counts of the
// environment, and a cgroup's CPU quota read from a cgroup tree made here
// (v2 and v1 layouts, the tightest quota along the path up).
#include "base/thread_budget.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "files.hpp"

namespace {

using vt_test::ScratchDir;

TEST(ThreadBudget, CountsFromTheEnvironmentArePositiveWholeNumbers) {
  EXPECT_EQ(vt::positive_count("4"), 4);
  EXPECT_EQ(vt::positive_count("8,4,2"), 8);  // OMP_NUM_THREADS's nested levels
  for (const char* bad : {"", "0", "-2", "two", "3x", "1e3", "99999999999"})
    EXPECT_FALSE(vt::positive_count(bad).has_value()) << bad;
  EXPECT_FALSE(vt::positive_count(nullptr).has_value());
}

TEST(ThreadBudget, TheTightestQuotaAlongTheCgroupPathV2) {
  const ScratchDir dir;
  dir.write("self", "0::/job/step\n");
  dir.write("root/cpu.max", "max 100000\n");
  dir.write("root/job/cpu.max", "250000 100000\n");
  dir.write("root/job/step/cpu.max", "150000 100000\n");
  const auto quota = vt::cgroup_cpu_quota(dir.file("self"), dir.file("root"));
  ASSERT_TRUE(quota.has_value());
  EXPECT_DOUBLE_EQ(*quota, 1.5);
  dir.write("root/job/cpu.max", "50000 100000\n");  // the parent's is tighter
  EXPECT_DOUBLE_EQ(*vt::cgroup_cpu_quota(dir.file("self"), dir.file("root")), 0.5);
}

TEST(ThreadBudget, NoQuotaWhereTheCgroupSetsNone) {
  const ScratchDir dir;
  dir.write("self", "0::/job\n");
  dir.write("root/cpu.max", "max 100000\n");
  dir.write("root/job/cpu.max", "max 100000\n");
  EXPECT_FALSE(vt::cgroup_cpu_quota(dir.file("self"), dir.file("root")).has_value());
  EXPECT_FALSE(vt::cgroup_cpu_quota(dir.file("missing"), dir.file("root")).has_value());
}

TEST(ThreadBudget, TheQuotaOfACgroupV1CpuController) {
  const ScratchDir dir;
  dir.write("self", "12:memory:/job\n4:cpu,cpuacct:/job\n");
  dir.write("root/cpu,cpuacct/job/cpu.cfs_quota_us", "300000\n");
  dir.write("root/cpu,cpuacct/job/cpu.cfs_period_us", "100000\n");
  EXPECT_DOUBLE_EQ(*vt::cgroup_cpu_quota(dir.file("self"), dir.file("root")), 3.0);
  dir.write("root/cpu,cpuacct/job/cpu.cfs_quota_us", "-1\n");  // none
  EXPECT_FALSE(vt::cgroup_cpu_quota(dir.file("self"), dir.file("root")).has_value());
}

TEST(ThreadBudget, AtLeastOneThreadFromTheAffinityMask) {
  const vt::ThreadBudget budget = vt::thread_budget();
  EXPECT_GE(budget.threads, 1);
  EXPECT_GE(vt::affinity_cpus(), 1);
  EXPECT_FALSE(budget.source.empty());
}

}  // namespace
