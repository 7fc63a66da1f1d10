// What a run observes when it samples, and how the observations fill the
// tables of results.h5: `series` (every sample) and `periods` (every whole
// vibration period).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "config/config.hpp"
#include "io/series_file.hpp"
#include "observe/dynamic_response.hpp"
#include "observe/energy_balance.hpp"
#include "observe/macroscopic.hpp"
#include "observe/micromechanics.hpp"
#include "protocol/protocol.hpp"

namespace vt {

struct Observation {
  double t = 0.0;
  std::int64_t step = 0;
  Stage stage = Stage::Compaction;
  Macroscopic macro;
  Network network;
  EnergyBalance energy;
};

// The state of `sim` as a sample sees it; `initial_energy` is E_0 of the run.
Observation observe(const Simulation& sim, const ProtocolState& state, const Config& config,
                    double initial_energy);

// With `rolling` (a run with rolling resistance), the ledger's rolling term
// too; with `periodic` (a periodic cell), the kinetic part of the stresses.
std::vector<SeriesColumn> series_columns(bool rolling, bool periodic = false);
// One row in the order of series_columns() for this run.
std::vector<double> series_row(const Simulation& sim, const Observation& o);

std::vector<SeriesColumn> period_columns();

// The contact-network quantities summary.json reports at A and B, by name.
std::vector<std::pair<std::string, double>> network_values(const Network& n);

}  // namespace vt
