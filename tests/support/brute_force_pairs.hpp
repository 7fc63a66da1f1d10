// The O(N^2) twin of the neighbour list's pair search: every pair whose
// centre distance is below R_a + R_b + cutoff_extra, in (a, b) order with
// a < b. The oracle of the cell list and the Verlet lists.
#pragma once

#include <utility>
#include <vector>

#include "engine/contacts.hpp"
#include "engine/particles.hpp"

namespace vt_test {

inline std::vector<std::pair<vt::Index, vt::Index>> brute_force_pairs(const vt::Particles& p,
                                                                      double cutoff_extra) {
  std::vector<std::pair<vt::Index, vt::Index>> result;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = (p.position(j) - p.position(i)).norm();
      if (d < p.radius[i] + p.radius[j] + cutoff_extra)
        result.emplace_back(static_cast<vt::Index>(i), static_cast<vt::Index>(j));
    }
  return result;
}

}  // namespace vt_test
