#include "vibrotriax/cell_list.hpp"

#include <algorithm>
#include <cmath>

namespace vt {

void CellList::build(const Particles& p, const std::array<double, 3>& lo,
                     const std::array<double, 3>& hi, double min_cell_size) {
  cell_size = min_cell_size;
  int ncells = 1;
  for (int k = 0; k < 3; ++k) {
    const double extent = std::max(hi[k] - lo[k], min_cell_size);
    // Fewer, larger cells: every cell is at least min_cell_size wide, so a
    // pair within the cutoff is always in the same or an adjacent cell.
    dims[k] = std::max(1, static_cast<int>(extent / min_cell_size));
    origin[k] = lo[k];
    ncells *= dims[k];
  }
  std::array<double, 3> inv_width;
  for (int k = 0; k < 3; ++k)
    inv_width[k] = dims[k] / std::max(hi[k] - lo[k], min_cell_size);

  const std::size_t n = p.size();
  cell_of.resize(n);
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    for (int k = 0; k < 3; ++k) {
      const double f = std::floor((pos[k][i] - origin[k]) * inv_width[k]);
      // Clamp in floating point first: a wild coordinate must not overflow
      // int, and a NaN (which clamp passes through) goes to cell 0.
      c[k] = f >= 0.0 ? static_cast<int>(std::min(f, static_cast<double>(dims[k] - 1))) : 0;
    }
    cell_of[i] = cell_index(c[0], c[1], c[2]);
  }

  cell_begin.assign(static_cast<std::size_t>(ncells) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_begin[cell_of[i] + 1];
  for (int c = 0; c < ncells; ++c) cell_begin[c + 1] += cell_begin[c];
  sorted.resize(n);
  // Scatter in increasing particle order, so each cell lists its particles
  // sorted: the result does not depend on anything but the positions.
  fill_cursor.assign(cell_begin.begin(), cell_begin.end() - 1);
  for (std::size_t i = 0; i < n; ++i) sorted[fill_cursor[cell_of[i]]++] = static_cast<Index>(i);
}

}  // namespace vt
