#include "vibrotriax/particles.hpp"

#include <numbers>

namespace vt {

void Particles::resize(std::size_t n) {
  for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &radius, &mass, &inertia})
    a->resize(n, 0.0);
  id.resize(n, 0);
}

void Particles::permute(const AlignedVector<std::int32_t>& order, AlignedVector<double>& scratch) {
  const std::size_t n = size();
  scratch.resize(n);
  for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &radius, &mass, &inertia}) {
    for (std::size_t k = 0; k < n; ++k) scratch[k] = (*a)[static_cast<std::size_t>(order[k])];
    a->swap(scratch);
  }
  // Ids are integers below 2^53, exact in a double.
  for (std::size_t k = 0; k < n; ++k) scratch[k] = static_cast<double>(id[static_cast<std::size_t>(order[k])]);
  for (std::size_t k = 0; k < n; ++k) id[k] = static_cast<std::int64_t>(scratch[k]);
}

void Particles::set_sphere(std::size_t i, const Vec3& position, double r, double density) {
  set_position(i, position);
  radius[i] = r;
  mass[i] = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  inertia[i] = 0.4 * mass[i] * r * r;
}

}  // namespace vt
