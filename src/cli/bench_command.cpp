// `vibrotriax bench`: the cost of a particle-step on a fixed workload, with
// the step's stage breakdown from Simulation::times, as a table on stdout and
// optionally as JSON (perf/run.sh collects those into perf/results/).
#include <cstdint>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include "base/thread_budget.hpp"
#include "bench/bench_args.hpp"
#include "bench/bench_harness.hpp"
#include "bench/bench_result.hpp"
#include "bench/bench_workloads.hpp"
#include "cli/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"

namespace vt::cli {

namespace {

int bench(const BenchArgs& args) {
  omp_set_num_threads(args.threads > 0 ? args.threads : thread_budget().threads);
  const double load = load_average();
  try {
    BenchResult r = args.workload == "reference" ? bench_reference(args) : bench_lattice(args);
    r.threads = omp_get_max_threads();
    r.repeat = args.repeat;
    r.load = load;
    fmt::print("{}", to_text(r));
    if (!args.json.empty()) write_file_atomically(args.json, vt::to_text(to_json(r)));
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
                  "default specimen vibrating from point A (prepared once, ~6 s, then cached)")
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
  cmd->add_option("--threads", args->threads,
                  "OpenMP threads (default: the CPUs this process may use)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--json", args->json, "Also write the results to this JSON file");
  CLI::Option* sets = cmd->add_option(
      "--set", args->overrides,
      "Override a config key, e.g. --set particles.contact_law=hertz_mindlin (repeatable): "
      "of the built-in config for the lattice, of --config for the reference");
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
  from_checkpoint->excludes(config)->excludes(cache)->excludes(sets);
  // The reference specimen has the size of its config; a --particles there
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
