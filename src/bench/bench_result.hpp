// What one `vibrotriax bench` run measured, and how it is reported: a table
// on stdout and the JSON that perf/run.sh collects into perf/results/.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bench/bench_harness.hpp"
#include "engine/simulation.hpp"
#include "io/json.hpp"

namespace vt::cli {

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

// The contacts and slots of the state after the timed steps.
void count_contacts(const Simulation& sim, BenchResult& r);

std::string to_text(const BenchResult& r);
Json to_json(const BenchResult& r);

}  // namespace vt::cli
