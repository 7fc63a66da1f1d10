// The options of `vibrotriax bench`, shared by its workloads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vt::cli {

struct BenchArgs {
  std::string workload = "lattice";
  std::int64_t particles = 10000;
  std::int64_t steps = 1000;
  std::int64_t warmup = 100;
  int repeat = 1;
  int threads = 0;
  std::string json;
  // Config keys set as `run --set` does, e.g. particles.contact_law=hertz_mindlin:
  // on the built-in config for the lattice, on --config for the reference.
  std::vector<std::string> overrides;
  // Reference workload only: the config whose point A is timed (default: the
  // built-in reference config, configs/paper.toml), the cache directory of
  // point-A states, or a run's point-A checkpoint instead of either.
  std::string config;
  std::string cache;
  std::string from_checkpoint;
  // Lattice only, to measure what the spatial reordering buys: particles
  // stored in random order, and the builds between renumberings (-1: the
  // config's integrator.reorder_every; 0: never).
  bool shuffle = false;
  std::int64_t reorder_every = -1;
};

}  // namespace vt::cli
