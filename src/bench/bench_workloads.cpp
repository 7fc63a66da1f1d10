#include "bench/bench_workloads.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "bench/bench_cache.hpp"
#include "checkpoint/checkpoint.hpp"
#include "config/config.hpp"
#include "protocol/protocol.hpp"
#include "setup/lattice_pack.hpp"
#include "setup/specimen_checks.hpp"

namespace vt::cli {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The state to time and the config that continues it.
struct PointA {
  Config config;
  PointAState state;
  std::string source;  // "checkpoint", "cache" or "prepared"
  std::string file;    // the checkpoint or cache file ("" if not cached)
  std::string origin;  // for the description
};

// A run's point-A checkpoint (--from-checkpoint FILE or RUN_DIR); any problem
// with it is bad input (exit 2).
PointA point_a_from_checkpoint(const std::string& file_or_dir) {
  const std::string path = find_point_a_checkpoint(file_or_dir);
  Checkpoint c;
  try {
    c = read_checkpoint(path);
  } catch (const std::exception& e) {
    throw std::invalid_argument(e.what());
  }
  if (!is_point_a(c.protocol))
    throw std::invalid_argument(fmt::format(
        "{}: not a point-A state ({}{} at step {}): --from-checkpoint takes the checkpoint a "
        "run writes when its shear reaches point A (RUN/checkpoints/point-A.h5), or the run "
        "directory",
        path, stage_name(c.protocol.stage), c.protocol.past_point_a ? " past point A" : "",
        c.sim.step));
  fmt::print("point A from checkpoint {} (step {})\n", path, c.sim.step);
  return {std::move(c.config), {std::move(c.sim), c.protocol}, "checkpoint", path,
          "checkpoint " + path};
}

// Point A of `--config` (or the built-in reference config) from the cache,
// or prepared from scratch and cached. The cache is only an accelerator: a
// file that does not load is prepared again, and one that cannot be written
// leaves the bench running without it.
PointA point_a_cached(const BenchArgs& args) {
  PointA a;
  try {
    a.config = args.config.empty() ? parse_config("", "--set", args.overrides)
                                   : load_run_config(args.config, args.overrides);
  } catch (const std::exception& e) {  // ConfigError
    throw std::invalid_argument(e.what());
  }
  a.origin = args.config.empty() ? "reference specimen" : "specimen of " + args.config;
  std::string dir = args.cache;
  if (dir.empty()) {
    try {
      dir = default_bench_cache_dir();
    } catch (const std::exception& e) {
      fmt::print("note: {}; point A will not be cached\n", e.what());
    }
  }
  const std::string path = dir.empty() ? std::string() : point_a_cache_path(dir, a.config);
  const auto start = std::chrono::steady_clock::now();
  if (!path.empty()) {
    std::string why;
    if (load_cached_point_a(path, a.config, a.state, why)) {
      fmt::print("point A from cache {} (step {}, loaded in {:.2f} s)\n", path, a.state.sim.step,
                 seconds_since(start));
      a.source = "cache";
      a.file = path;
      return a;
    }
    std::error_code ec;
    if (std::filesystem::exists(path, ec))
      fmt::print("note: the cached point A is unusable and is prepared again: {}\n", why);
  }
  // The built-in config is the 1200-sphere reference specimen, whose
  // preparation time is known; other configs take what they take.
  const bool reference = config_hash(a.config) == config_hash(Config{});
  fmt::print("preparing point A (compaction and shear{}){}\n", reference ? ", ~6 s" : "",
             path.empty() ? std::string() : ", caching to " + path);
  std::fflush(stdout);
  a.state = run_to_point_a(a.config);
  fmt::print("point A reached at step {} after {:.1f} s\n", a.state.sim.step,
             seconds_since(start));
  a.source = "prepared";
  if (!path.empty()) {
    try {
      write_point_a_cache(path, a.config, a.state);
      a.file = path;
    } catch (const std::exception& e) {
      fmt::print("note: point A not cached: {}\n", e.what());
    }
  }
  return a;
}

}  // namespace

BenchResult bench_lattice(const BenchArgs& args) {
  BenchResult r;
  r.workload = "lattice";
  r.lattice_side = lattice_side_for(args.particles);
  r.baseline_rss = peak_rss_bytes();
  Config config;
  try {
    config = parse_config("", "--set", args.overrides);
  } catch (const std::exception& e) {  // ConfigError
    throw std::invalid_argument(e.what());
  }
  Simulation sim = lattice_pack(r.lattice_side, config);
  if (args.reorder_every >= 0) sim.neighbors = NeighborList(sim.neighbors.skin(), args.reorder_every);
  if (args.shuffle) {
    // A fixed random permutation: neighbours in space far apart in memory,
    // as a packing read from a file or generated at random would be.
    AlignedVector<std::int32_t> order(sim.particles.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), std::mt19937_64(12345));
    AlignedVector<double> scratch;
    sim.particles.permute(order, scratch);
  }
  r.particles = static_cast<std::int64_t>(sim.particles.size());
  r.reorder_every = sim.neighbors.reorder_every();
  r.shuffled = args.shuffle;
  r.description = fmt::format("simple-cubic {}^3, {}{}, {}", r.lattice_side,
                              sim.cell.periodic ? "periodic cell" : "fixed walls",
                              args.shuffle ? ", stored in random order" : "",
                              r.reorder_every > 0
                                  ? fmt::format("renumbered in cell order every {} builds",
                                                r.reorder_every)
                                  : std::string("never renumbered"));
  for (const std::string& set : args.overrides) r.description += ", " + set;
  r.dt = sim.dt;
  r.m = fastest_run(sim, [&] { sim.advance_one_step(); }, args);
  count_contacts(sim, r);
  r.peak_rss = peak_rss_bytes();
  return r;
}

BenchResult bench_reference(const BenchArgs& args) {
  BenchResult r;
  r.workload = "reference";
  r.baseline_rss = peak_rss_bytes();
  std::fflush(stdout);
  PointA a = args.from_checkpoint.empty() ? point_a_cached(args)
                                          : point_a_from_checkpoint(args.from_checkpoint);
  std::fflush(stdout);
  const Config& config = a.config;
  Simulation& sim = a.state.sim;
  Protocol protocol(config, sim, a.state.protocol);
  // The final stage starts at point A, so all of it is ahead.
  const std::int64_t remaining = std::llround(config.vibration.duration / sim.dt);
  const std::int64_t needed = args.warmup + args.repeat * args.steps;
  if (needed > remaining)
    throw std::invalid_argument(fmt::format(
        "--warmup + --repeat x --steps = {} exceeds the {} steps of the vibration stage",
        needed, remaining));
  r.particles = static_cast<std::int64_t>(sim.particles.size());
  r.description = fmt::format("{} from point A, {}", a.origin,
                              config.vibration.enabled ? "vibration" : "shear past A");
  for (const std::string& set : args.overrides) r.description += ", " + set;
  r.point_a_source = a.source;
  r.point_a_file = a.file;
  r.config_hash = config_hash(config);
  r.dt = sim.dt;
  r.m = fastest_run(sim, [&] { protocol.advance(); }, args);
  count_contacts(sim, r);
  r.peak_rss = peak_rss_bytes();
  return r;
}

}  // namespace vt::cli
