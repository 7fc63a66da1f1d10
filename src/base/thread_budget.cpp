#include "base/thread_budget.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace vt {

namespace {

namespace fs = std::filesystem;

// A quota file's CPUs: v2 "max 100000" or "150000 100000"; v1 two files.
std::optional<double> quota_in(const fs::path& dir) {
  std::ifstream v2(dir / "cpu.max");
  std::string quota;
  double period = 0.0;
  if (v2 >> quota >> period)
    return quota == "max" || !(period > 0.0) ? std::nullopt
                                             : std::optional(std::stod(quota) / period);
  std::ifstream v1_quota(dir / "cpu.cfs_quota_us"), v1_period(dir / "cpu.cfs_period_us");
  double us = 0.0;
  if (v1_quota >> us && v1_period >> period && us > 0.0 && period > 0.0) return us / period;
  return std::nullopt;
}

}  // namespace

std::optional<int> positive_count(const char* text) {
  if (text == nullptr) return std::nullopt;
  char* end = nullptr;
  const long n = std::strtol(text, &end, 10);
  if (end == text || (*end != '\0' && *end != ',') || n < 1 || n > 1 << 20) return std::nullopt;
  return static_cast<int>(n);
}

int affinity_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return std::max(1, CPU_COUNT(&set));
}

std::optional<double> cgroup_cpu_quota(const std::string& proc_self_cgroup,
                                       const std::string& cgroup_root) {
  // Lines "0::/path" (v2) or "N:cpu,cpuacct:/path" (v1).
  std::ifstream in(proc_self_cgroup);
  std::optional<double> tightest;
  for (std::string line; std::getline(in, line);) {
    const auto first = line.find(':'), second = line.find(':', first + 1);
    if (first == std::string::npos || second == std::string::npos) continue;
    const std::string controllers = line.substr(first + 1, second - first - 1);
    const fs::path path = fs::path(line.substr(second + 1)).relative_path();
    std::vector<fs::path> roots;
    if (controllers.empty()) {
      roots = {fs::path(cgroup_root)};
    } else if (("," + controllers + ",").find(",cpu,") != std::string::npos) {
      roots = {fs::path(cgroup_root) / controllers, fs::path(cgroup_root) / "cpu"};
    } else {
      continue;
    }
    for (const fs::path& root : roots)
      for (fs::path dir = root / path;; dir = dir.parent_path()) {
        if (const auto q = quota_in(dir)) tightest = std::min(tightest.value_or(*q), *q);
        if (dir == root || !dir.has_relative_path() || dir.parent_path() == dir) break;
      }
  }
  return tightest;
}

ThreadBudget thread_budget() {
  if (const auto n = positive_count(std::getenv("OMP_NUM_THREADS")))
    return {*n, fmt::format("OMP_NUM_THREADS={}", *n)};
  const int affinity = affinity_cpus();
  ThreadBudget budget{affinity, fmt::format("the affinity mask ({} CPU{})", affinity,
                                            affinity == 1 ? "" : "s")};
  if (const auto quota = cgroup_cpu_quota()) {
    const int whole = std::max(1, static_cast<int>(std::floor(*quota)));
    if (whole < budget.threads)
      budget = {whole, fmt::format("the cgroup CPU quota ({:.3g} CPUs)", *quota)};
  }
  if (const auto slurm = positive_count(std::getenv("SLURM_CPUS_PER_TASK")))
    if (*slurm < budget.threads) budget = {*slurm, fmt::format("SLURM_CPUS_PER_TASK={}", *slurm)};
  return budget;
}

}  // namespace vt
