// The broad phase's grid: the particles binned into cubes (a linked-cell
// list, as Cabana's LinkedCellList; "bins" here, as in LAMMPS, so that
// "cell" means only the triaxial cell) by counting sort: count particles per
// bin, prefix-scan the counts, scatter the indices.
#pragma once

#include <array>

#include "base/aligned_vector.hpp"
#include "engine/contacts.hpp"
#include "engine/particles.hpp"

namespace vt {

struct Bins {
  std::array<double, 3> origin{};
  double bin_size = 0.0;
  std::array<int, 3> dims{1, 1, 1};
  AlignedVector<Index> bin_begin;    // bins + 1 offsets into `sorted`
  AlignedVector<Index> sorted;       // particle indices grouped by bin
  AlignedVector<Index> bin_of;       // bin of each particle
  AlignedVector<Index> fill_cursor;  // scratch for the scatter

  // Bins the particles into cubes of at least `min_bin_size` covering the
  // box [lo, hi]; particles outside the box go to the nearest bin.
  void build(const Particles& p, const std::array<double, 3>& lo,
             const std::array<double, 3>& hi, double min_bin_size);

  int bin_index(int ix, int iy, int iz) const { return (iz * dims[1] + iy) * dims[0] + ix; }
  std::array<int, 3> bin_coords(int bin) const {
    return {bin % dims[0], (bin / dims[0]) % dims[1], bin / (dims[0] * dims[1])};
  }
};

}  // namespace vt
