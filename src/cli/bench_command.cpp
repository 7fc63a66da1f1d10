// `vibrotriax bench`: the cost of a particle-step on a fixed workload, with
// the step's stage breakdown from Simulation::times, as a table on stdout and
// optionally as JSON (perf/run.sh collects those into perf/results/).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <omp.h>

#include "cli/commands.hpp"
#include "vibrotriax/bench_cache.hpp"
#include "vibrotriax/checkpoint.hpp"
#include "vibrotriax/config.hpp"
#include "vibrotriax/experiment.hpp"
#include "vibrotriax/json_writer.hpp"
#include "vibrotriax/lattice_pack.hpp"
#include "vibrotriax/protocol.hpp"
#include "vibrotriax/simulation.hpp"

namespace vt::cli {

namespace {

struct BenchArgs {
  std::string workload = "lattice";
  std::int64_t particles = 10000;
  std::int64_t steps = 1000;
  std::int64_t warmup = 100;
  int repeat = 1;
  int threads = 0;
  std::string json;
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

// The instruction set the binary was compiled for (what the vectoriser could
// use), not what the machine offers.
const char* simd_isa() {
#if defined(VIBROTRIAX_SCALAR)
  return "none (scalar build, auto-vectorisation off)";
#elif defined(__AVX512F__)
  return "AVX-512 (8 doubles)";
#elif defined(__AVX2__)
  return "AVX2 (4 doubles)";
#elif defined(__SSE2__)
  return "SSE2 (2 doubles)";
#else
  return "none";
#endif
}

// The process's peak resident set so far; ru_maxrss is in KiB on Linux.
std::int64_t peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::int64_t>(usage.ru_maxrss) * 1024;
}

// User + system CPU seconds of the process so far, all threads.
double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// The 1-minute load average: on a shared machine, other processes' load is
// the first suspect when a number looks off.
double load_average() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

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

struct Stage {
  const char* key;     // in the JSON
  const char* label;   // in the table
  double seconds;
};

struct BenchResult {
  std::string workload;
  std::string description;
  std::int64_t reorder_every = 0;  // lattice: builds between renumberings (0: never)
  bool shuffled = false;            // lattice: started from a random storage order
  std::int64_t particles = 0;
  int lattice_side = 0;        // lattice workload only
  int threads = 1;
  int repeat = 1;
  double dt = 0.0;
  Measurement m;
  std::int64_t pair_contacts = 0, wall_contacts = 0, pair_slots = 0;
  std::int64_t baseline_rss = 0, peak_rss = 0;
  double load = 0.0;           // when the command started
  // Reference workload: where point A came from (cache, prepared,
  // checkpoint), the file, and the hash of the config that continues it.
  std::string point_a_source, point_a_file, config_hash;

  double particle_steps() const {
    return static_cast<double>(particles) * static_cast<double>(m.steps);
  }
  double particle_steps_per_second() const { return particle_steps() / m.wall_seconds; }
  double ns_per_particle_step() const { return 1e9 * m.wall_seconds / particle_steps(); }
  double seconds_per_step() const { return m.wall_seconds / static_cast<double>(m.steps); }
  // Memory the workload added to the process (its arrays), per particle: the
  // peak over what the process held before building it.
  double bytes_per_particle() const {
    return static_cast<double>(peak_rss - baseline_rss) / static_cast<double>(particles);
  }
  std::vector<Stage> stages() const {
    const StageTimes& t = m.times;
    std::vector<Stage> stages{{"neighbor_build", "neighbour build", t.neighbor_build},
            {"contact_kernel", "contact kernel", t.contact_kernel},
            {"sum_and_integration", "sum + integration", t.sum_and_integration},
            {"walls", "walls and servo", t.walls}};
    // Output is a stage of a run, not of the bench (it writes no series, no
    // snapshots, no checkpoints during the timed steps): listed only if
    // something ever makes it nonzero, so the rows still add up.
    if (t.output > 0.0) stages.push_back({"output", "output", t.output});
    // What the clock saw outside Simulation::advance_one_step: the
    // protocol's bookkeeping (stresses, windows) and the loop itself.
    stages.push_back({"other", "other (outside the step)", m.wall_seconds - t.total()});
    return stages;
  }
};

void count_contacts(const Simulation& sim, BenchResult& r) {
  r.pair_slots = static_cast<std::int64_t>(sim.pairs.size());
  for (std::size_t c = 0; c < sim.pairs.size(); ++c) r.pair_contacts += sim.pairs.overlap[c] > 0.0;
  for (std::size_t c = 0; c < sim.wall_contacts.size(); ++c)
    r.wall_contacts += sim.wall_contacts.overlap[c] > 0.0;
}

BenchResult bench_lattice(const BenchArgs& args) {
  BenchResult r;
  r.workload = "lattice";
  r.lattice_side = lattice_side_for(args.particles);
  r.baseline_rss = peak_rss_bytes();
  Simulation sim = lattice_pack(r.lattice_side);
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
  r.description = fmt::format("simple-cubic {}^3, fixed walls{}, {}", r.lattice_side,
                              args.shuffle ? ", stored in random order" : "",
                              r.reorder_every > 0
                                  ? fmt::format("renumbered in cell order every {} builds",
                                                r.reorder_every)
                                  : std::string("never renumbered"));
  r.dt = sim.dt;
  r.m = fastest_run(sim, [&] { sim.advance_one_step(); }, args);
  count_contacts(sim, r);
  r.peak_rss = peak_rss_bytes();
  return r;
}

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
        path, phase_name(c.protocol.phase), c.protocol.past_point_a ? " past point A" : "",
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
    if (!args.config.empty()) a.config = load_config(args.config);
  } catch (const std::exception& e) {  // ConfigError
    throw std::invalid_argument(e.what());
  }
  a.origin = args.config.empty() ? "reference sample" : "sample of " + args.config;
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
  // The built-in config is the 1200-sphere reference sample, whose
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
  r.point_a_source = a.source;
  r.point_a_file = a.file;
  r.config_hash = config_hash(config);
  r.dt = sim.dt;
  r.m = fastest_run(sim, [&] { protocol.advance(); }, args);
  count_contacts(sim, r);
  r.peak_rss = peak_rss_bytes();
  return r;
}

std::string to_text(const BenchResult& r) {
  std::string s;
  s += fmt::format("bench {}: {} particles ({}), {} thread{}, SIMD {}\n", r.workload, r.particles,
                   r.description, r.threads, r.threads == 1 ? "" : "s", simd_isa());
  s += fmt::format("  {} timed steps in {:.3f} s (fastest of {}), dt = {:.4g} s\n", r.m.steps,
                   r.m.wall_seconds, r.repeat, r.dt);
  s += fmt::format("  cpu/wall            {:.2f} (load average {:.2f} at the start)\n",
                   r.m.cpu_per_wall(), r.load);
  s += fmt::format("  particle-steps/s    {:.4g}  ({:.1f} ns per particle-step)\n",
                   r.particle_steps_per_second(), r.ns_per_particle_step());
  s += fmt::format("  time per step       {:.4g} ms\n", 1e3 * r.seconds_per_step());
  s += fmt::format("  contacts            {} sphere-sphere ({} slots) + {} wall, "
                   "{:.2f} per particle\n",
                   r.pair_contacts, r.pair_slots, r.wall_contacts,
                   static_cast<double>(2 * r.pair_contacts + r.wall_contacts) /
                       static_cast<double>(r.particles));
  s += fmt::format("  neighbour rebuilds  {} during the timed steps\n", r.m.rebuilds);
  s += fmt::format("  OpenMP              {:.2f} parallel regions and {:.2f} barriers per step "
                   "(none on one thread); {:.2f} % of the step in single-thread sections\n",
                   r.m.times.parallel_regions_per_step(), r.m.times.barriers_per_step(),
                   100.0 * r.m.times.serial_fraction());
  s += fmt::format("  peak RSS            {:.1f} MiB, {:.0f} bytes per particle above the "
                   "{:.1f} MiB baseline\n",
                   static_cast<double>(r.peak_rss) / 1048576.0, r.bytes_per_particle(),
                   static_cast<double>(r.baseline_rss) / 1048576.0);
  s += fmt::format("\n  {:<26} {:>10} {:>10}\n", "stage", "seconds", "% of step");
  for (const Stage& st : r.stages())
    s += fmt::format("  {:<26} {:>10.4f} {:>10.1f}\n", st.label, st.seconds,
                     100.0 * st.seconds / r.m.wall_seconds);
  s += fmt::format("  {:<26} {:>10.4f} {:>10.1f}\n", "total", r.m.wall_seconds, 100.0);
  return s;
}

JsonObject to_json(const BenchResult& r) {
  JsonObject stages;
  for (const Stage& st : r.stages()) stages.add(st.key, st.seconds);
  JsonObject j;
  j.add("workload", r.workload)
      .add("description", r.description)
      .add("particles", r.particles);
  if (r.lattice_side > 0)
    j.add("lattice_side", r.lattice_side).add("shuffled", r.shuffled).add("reorder_every", r.reorder_every);
  if (!r.point_a_source.empty())
    j.add("point_a_source", r.point_a_source)
        .add("point_a_file", r.point_a_file)
        .add("config_hash", r.config_hash);
  j.add("steps", r.m.steps)
      .add("repeat", r.repeat)
      .add("wall_seconds", r.m.wall_seconds)
      .add("particle_steps_per_second", r.particle_steps_per_second())
      .add("ns_per_particle_step", r.ns_per_particle_step())
      .add("seconds_per_step", r.seconds_per_step())
      .add("threads", r.threads)
      .add("peak_rss_bytes", r.peak_rss)
      .add("baseline_rss_bytes", r.baseline_rss)
      .add("bytes_per_particle", r.bytes_per_particle())
      .add("simd", simd_isa())
      .add("cpu_seconds", r.m.cpu_seconds)
      .add("cpu_per_wall", r.m.cpu_per_wall())
      .add("load_average", r.load)
      .add("stages", stages)
      .add("contacts", r.pair_contacts)
      .add("wall_contacts", r.wall_contacts)
      .add("contact_slots", r.pair_slots)
      .add("neighbor_rebuilds", r.m.rebuilds)
      .add("parallel_regions_per_step", r.m.times.parallel_regions_per_step())
      .add("barriers_per_step", r.m.times.barriers_per_step())
      .add("serial_fraction", r.m.times.serial_fraction())
      .add("dt", r.dt)
      .add("build_type", VIBROTRIAX_BUILD_TYPE)
      .add("compiler", __VERSION__)
      .add("code_version", VIBROTRIAX_VERSION);
  return j;
}

int bench(const BenchArgs& args) {
  if (args.threads > 0) omp_set_num_threads(args.threads);
  const double load = load_average();
  try {
    BenchResult r = args.workload == "reference" ? bench_reference(args) : bench_lattice(args);
    r.threads = omp_get_max_threads();
    r.repeat = args.repeat;
    r.load = load;
    fmt::print("{}", to_text(r));
    if (!args.json.empty()) write_file_atomically(args.json, to_json(r).dump() + "\n");
    return 0;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

}  // namespace

Command add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Measure particle-steps per second and the step's stage breakdown");
  cmd->add_option("--workload", args->workload,
                  "lattice: simple-cubic pack, every neighbour in contact; reference: the "
                  "default sample vibrating from point A (prepared once, ~6 s, then cached)")
      ->check(CLI::IsMember({"lattice", "reference"}))
      ->capture_default_str();
  CLI::Option* particles =
      cmd->add_option("--particles", args->particles,
                      "Lattice size, rounded to the nearest n^3 (the report gives the actual N)")
          ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 30))
          ->capture_default_str();
  cmd->add_option("--steps", args->steps, "Timed steps")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--warmup", args->warmup, "Untimed steps before the timed ones")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--repeat", args->repeat,
                  "Timed runs of --steps each; the fastest is reported")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--json", args->json, "Also write the results to this JSON file");
  CLI::Option* shuffle =
      cmd->add_flag("--shuffle", args->shuffle,
                    "Lattice: store the particles in random order (to measure the reordering)");
  CLI::Option* reorder_every =
      cmd->add_option("--reorder-every", args->reorder_every,
                      "Lattice: neighbour builds between renumberings in cell order (0: never; "
                      "default: the config's integrator.reorder_every)")
          ->check(CLI::NonNegativeNumber);
  CLI::Option* config =
      cmd->add_option("--config", args->config,
                      "Reference workload: the config whose point A is timed (default: the "
                      "built-in reference config, as configs/paper.toml)");
  CLI::Option* cache =
      cmd->add_option("--cache", args->cache,
                      "Reference workload: directory of cached point-A states (default: "
                      "$XDG_CACHE_HOME/vibrotriax or ~/.cache/vibrotriax)");
  CLI::Option* from_checkpoint =
      cmd->add_option("--from-checkpoint", args->from_checkpoint,
                      "Reference workload: time from a run's point A instead, given as the "
                      "run directory or its checkpoints/point-A.h5 (its config comes with it)");
  from_checkpoint->excludes(config)->excludes(cache);
  // The reference sample has the size of its config; a --particles there
  // would silently measure something else than asked, and the options of
  // the reference workload would be silently ignored by the lattice.
  cmd->callback([args, particles, shuffle, reorder_every, config, cache, from_checkpoint] {
    for (const CLI::Option* o : {particles, shuffle, reorder_every})
      if (args->workload == "reference" && o->count() > 0)
        throw CLI::ValidationError(o->get_name(), "applies to the lattice workload only");
    for (const CLI::Option* o : {config, cache, from_checkpoint})
      if (args->workload != "reference" && o->count() > 0)
        throw CLI::ValidationError(o->get_name(), "applies to the reference workload only");
  });
  return {cmd, [args] { return bench(*args); }};
}

}  // namespace vt::cli
