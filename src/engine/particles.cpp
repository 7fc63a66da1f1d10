#include "engine/particles.hpp"

namespace vt {

void Particles::resize(std::size_t n) {
  for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &radius})
    a->resize(n, 0.0);
  id.resize(n, 0);
}

void Particles::permute(const AlignedVector<std::int32_t>& order, AlignedVector<double>& scratch) {
  const std::size_t n = size();
  scratch.resize(n);
  for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &radius}) {
    for (std::size_t k = 0; k < n; ++k) scratch[k] = (*a)[static_cast<std::size_t>(order[k])];
    a->swap(scratch);
  }
  // Ids are 32-bit integers, exact in a double.
  for (std::size_t k = 0; k < n; ++k) scratch[k] = static_cast<double>(id[static_cast<std::size_t>(order[k])]);
  for (std::size_t k = 0; k < n; ++k) id[k] = static_cast<std::int32_t>(scratch[k]);
}

}  // namespace vt
