// The sizes beyond which a run is refused before it starts, each tied to
// what it protects: memory, 32-bit indices, or a run that would never end.
// validate() (config.cpp) checks configs against them; the code that
// allocates (engine/bins.cpp, setup/packing.cpp) checks them again for direct callers.
#pragma once

#include <cstdint>

namespace vt {

// A run holds about 700 bytes per particle (state, pair and wall slots,
// neighbour scratch): 10^8 particles is 70 GB, more than any node we run on
// has, and keeps every slot index well inside the 32-bit vt::Index (about
// 10 pair slots per particle).
inline constexpr std::int64_t kMaxParticles = 100'000'000;

// A periodic cell's neighbour search packs a partner's index and its
// image's shift (27 cases) into one 32-bit key, j * 32 + shift
// (engine/neighbor_list.hpp): 2^26, some 67 million spheres.
inline constexpr std::int64_t kMaxPeriodicParticles = std::int64_t{1} << 26;

// The broad phase's bins: one 32-bit offset per bin, scanned at every
// neighbour build. 2^30 bins is 4 GB of offsets alone; a box that needs
// more is a box far larger than its particles (a radius too small for
// cell.size), never a useful run. Also keeps bin numbers inside int.
inline constexpr std::int64_t kMaxBins = std::int64_t{1} << 30;

// Time steps a run may take: the reference experiment takes about 5 x 10^5;
// 10^10 steps would take weeks even for a small specimen (about 10^5 steps/s
// at 1200 spheres on one core), so a config that needs more (a tiny radius,
// hence a tiny dt; a tiny strain rate) is a mistake, not a plan.
inline constexpr double kMaxSteps = 1e10;

}  // namespace vt
