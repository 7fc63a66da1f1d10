// How many threads this process may use, and what said so: the default
// thread count of run, resume, sweep, study and bench. A machine's core
// count is rarely the answer: taskset and Slurm bind a process to fewer
// CPUs, a container's cgroup may grant a fraction of them, and a user or a
// job script may have said how many with OMP_NUM_THREADS or
// --cpus-per-task.
#pragma once

#include <optional>
#include <string>

namespace vt {

struct ThreadBudget {
  int threads = 1;
  // What set the number, as the banner says it: "OMP_NUM_THREADS=4",
  // "SLURM_CPUS_PER_TASK=8", "the affinity mask (2 CPUs)", "the cgroup
  // CPU quota (1.5 CPUs)".
  std::string source;
};

// OMP_NUM_THREADS when set (the user's word); else the smallest of the
// CPUs in this process's affinity mask, its cgroup's CPU quota (whole CPUs,
// at least one) and SLURM_CPUS_PER_TASK.
ThreadBudget thread_budget();

// The pieces, for tests and for the messages.
int affinity_cpus();  // CPUs in the affinity mask (sched_getaffinity), at least 1
// The CPU quota of the cgroup (v2 cpu.max, or v1 cfs_quota_us / cfs_period_us)
// that this process is in, read below `cgroup_root` for the path that
// `proc_self_cgroup` names, the tightest along the path up; none without one.
std::optional<double> cgroup_cpu_quota(const std::string& proc_self_cgroup = "/proc/self/cgroup",
                                       const std::string& cgroup_root = "/sys/fs/cgroup");
// A positive whole number from the environment (OMP_NUM_THREADS takes the
// first of its comma-separated list); none when unset or malformed.
std::optional<int> positive_count(const char* text);

}  // namespace vt
