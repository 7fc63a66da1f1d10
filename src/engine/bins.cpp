#include "engine/bins.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "base/limits.hpp"

namespace vt {

void Bins::build(const Particles& p, const std::array<double, 3>& lo,
                     const std::array<double, 3>& hi, double min_bin_size) {
  bin_size = min_bin_size;
  // The count in floating point first: a box far larger than its bins (a
  // tiny radius, a wild coordinate) must be refused, not overflow int.
  double count = 1.0;
  std::array<double, 3> per_axis;
  for (std::size_t k = 0; k < 3; ++k) {
    const double extent = std::max(hi[k] - lo[k], min_bin_size);
    // Fewer, larger bins: every bin is at least min_bin_size wide, so a
    // pair within the cutoff is always in the same or an adjacent bin.
    per_axis[k] = std::max(1.0, std::floor(extent / min_bin_size));
    count *= per_axis[k];
  }
  if (!(count <= static_cast<double>(kMaxBins)))
    throw std::length_error(fmt::format(
        "the particles span {} x {} x {} m, which in neighbour bins of {} m is {:.3g} bins, "
        "more than the limit of {}: the particles are too small for the box",
        hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], min_bin_size, count, kMaxBins));
  std::size_t nbins = 1;
  std::array<double, 3> inv_width;
  for (std::size_t k = 0; k < 3; ++k) {
    dims[k] = static_cast<int>(per_axis[k]);
    origin[k] = lo[k];
    nbins *= static_cast<std::size_t>(dims[k]);
    inv_width[k] = dims[k] / std::max(hi[k] - lo[k], min_bin_size);
  }

  const std::size_t n = p.size();
  bin_of.resize(n);
  const std::array<const double*, 3> pos{p.x.data(), p.y.data(), p.z.data()};
  for (std::size_t i = 0; i < n; ++i) {
    std::array<int, 3> c;
    for (std::size_t k = 0; k < 3; ++k) {
      const double f = std::floor((pos[k][i] - origin[k]) * inv_width[k]);
      // Clamp in floating point first: a wild coordinate must not overflow
      // int, and a NaN (which clamp passes through) goes to bin 0.
      c[k] = f >= 0.0 ? static_cast<int>(std::min(f, static_cast<double>(dims[k] - 1))) : 0;
    }
    bin_of[i] = bin_index(c[0], c[1], c[2]);
  }

  // Bin numbers are never negative: the unsigned casts below are exact.
  bin_begin.assign(nbins + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++bin_begin[static_cast<std::size_t>(bin_of[i]) + 1];
  for (std::size_t c = 0; c < nbins; ++c) bin_begin[c + 1] += bin_begin[c];
  sorted.resize(n);
  // Scatter in increasing particle order, so each bin lists its particles
  // sorted: the result does not depend on anything but the positions.
  fill_cursor.assign(bin_begin.begin(), bin_begin.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    sorted[static_cast<std::size_t>(fill_cursor[static_cast<std::size_t>(bin_of[i])]++)] =
        static_cast<Index>(i);
}

}  // namespace vt
