// A linked-cell list built by counting sort (as Cabana's LinkedCellList):
// count particles per cell, prefix-scan the counts, scatter the indices.
#pragma once

#include <array>

#include "base/aligned_vector.hpp"
#include "engine/contacts.hpp"
#include "engine/particles.hpp"

namespace vt {

struct CellList {
  std::array<double, 3> origin{};
  double cell_size = 0.0;
  std::array<int, 3> dims{1, 1, 1};
  AlignedVector<Index> cell_begin;   // ncells + 1 offsets into `sorted`
  AlignedVector<Index> sorted;       // particle indices grouped by cell
  AlignedVector<Index> cell_of;      // cell of each particle
  AlignedVector<Index> fill_cursor;  // scratch for the scatter

  // Bins the particles into cubic cells of at least `min_cell_size` covering
  // the box [lo, hi]; particles outside the box go to the nearest cell.
  void build(const Particles& p, const std::array<double, 3>& lo,
             const std::array<double, 3>& hi, double min_cell_size);

  int cell_index(int ix, int iy, int iz) const { return (iz * dims[1] + iy) * dims[0] + ix; }
  std::array<int, 3> cell_coords(int cell) const {
    return {cell % dims[0], (cell / dims[0]) % dims[1], cell / (dims[0] * dims[1])};
  }
};

}  // namespace vt
