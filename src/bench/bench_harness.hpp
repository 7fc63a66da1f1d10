// How `vibrotriax bench` measures: timed steps after a warm-up, the fastest
// of several runs, and what the machine says about the process (CPU time,
// peak memory, load).
#pragma once

#include <chrono>
#include <cstdint>

#include "bench/bench_args.hpp"
#include "engine/simulation.hpp"

namespace vt::cli {

// The instruction set the binary was compiled for (what the vectoriser could
// use), not what the machine offers.
const char* simd_isa();
// The process's peak resident set so far.
std::int64_t peak_rss_bytes();
// User + system CPU seconds of the process so far, all threads.
double cpu_seconds();
// The 1-minute load average: on a shared machine, other processes' load is
// the first suspect when a number looks off.
double load_average();

struct Measurement {
  std::int64_t steps = 0;
  double wall_seconds = 0.0;
  StageTimes times;
  std::int64_t rebuilds = 0;   // neighbour-list builds during the timed steps
  // CPU seconds of the timed steps, all threads. Over wall seconds, about
  // the thread count when the threads had their cores, less when other
  // processes took them (or a thread slept at a barrier).
  double cpu_seconds = 0.0;
  double cpu_per_wall() const { return cpu_seconds / wall_seconds; }
};

// `steps` timed steps; the stage timers restart with them.
template <class Step>
Measurement measure(Simulation& sim, Step& step, std::int64_t steps) {
  sim.times = {};
  const std::int64_t builds_before = sim.neighbors.builds();
  const double cpu_before = cpu_seconds();
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t s = 0; s < steps; ++s) step();
  const auto stop = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(stop - start).count();
  return {steps, wall, sim.times, sim.neighbors.builds() - builds_before,
          cpu_seconds() - cpu_before};
}

// `warmup` untimed steps (first neighbour build, caches, page faults), then
// the fastest of `repeat` timed runs of `steps`: on a shared machine, the one
// least disturbed by other processes.
template <class Step>
Measurement fastest_run(Simulation& sim, Step step, const BenchArgs& args) {
  for (std::int64_t s = 0; s < args.warmup; ++s) step();
  Measurement best;
  for (int k = 0; k < args.repeat; ++k) {
    const Measurement m = measure(sim, step, args.steps);
    if (k == 0 || m.wall_seconds < best.wall_seconds) best = m;
  }
  return best;
}

}  // namespace vt::cli
