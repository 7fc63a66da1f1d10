// The columns of the `series` output and how a sample fills them.
#pragma once

#include <vector>

#include "vibrotriax/diagnostics.hpp"
#include "vibrotriax/protocol.hpp"
#include "vibrotriax/series_file.hpp"

namespace vt {

std::vector<SeriesColumn> series_columns();

// One row in the order of series_columns().
std::vector<double> series_row(const Simulation& sim, Phase phase, const Diagnostics& d);

}  // namespace vt
