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
#include "observe/field_variables.hpp"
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
  FieldVariables field;
  EnergyBalance energy;
};

// The state of `sim` as a sample sees it; `initial_energy` is E_0 of the run.
Observation observe(const Simulation& sim, const ProtocolState& state, const Config& config,
                    double initial_energy);

// Which columns a run's tables hold. `rolling` (a run with rolling
// resistance): the ledger's rolling term; `periodic` (a periodic cell): the
// kinetic part of the stresses; `field` (every run since the field's
// variables, last in each row): granular temperature, inertial number and
// contact strain. A resumed run keeps the layout its journal began with.
struct TableLayout {
  bool rolling = false;
  bool periodic = false;
  bool field = true;
  bool rest = false;  // a test program with a rest: the phase column's description names 4
};

std::vector<SeriesColumn> series_columns(const TableLayout& layout);
// One row in the order of series_columns(layout).
std::vector<double> series_row(const Simulation& sim, const Observation& o,
                               const TableLayout& layout);

std::vector<SeriesColumn> period_columns(const TableLayout& layout);
std::vector<double> period_row(const PeriodResponse& r, const TableLayout& layout);

// The contact-network quantities summary.json reports at A and B, by name.
std::vector<std::pair<std::string, double>> network_values(const Network& n);
// The same for the field's variables (their own record: a checkpoint of an
// older version has the network's alone).
std::vector<std::pair<std::string, double>> field_values(const FieldVariables& f);

}  // namespace vt
