// Sphere state in structure-of-arrays form: one contiguous aligned array per
// component, so the contact kernel and the integrator stream through memory.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "vibrotriax/aligned_vector.hpp"

namespace vt {

using Vec3 = Eigen::Vector3d;

struct Particles {
  // Positions at integer steps, velocities and spins at half steps (leapfrog).
  AlignedVector<double> x, y, z;
  AlignedVector<double> vx, vy, vz;
  AlignedVector<double> wx, wy, wz;
  // (Contact forces and torques are not stored: force_sum.hpp.)
  AlignedVector<double> radius, mass, inertia;
  // Stable identity (input order); storage order may change when reordering.
  AlignedVector<std::int64_t> id;

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);

  Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Vec3 spin(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
  void set_position(std::size_t i, const Vec3& p) { x[i] = p.x(); y[i] = p.y(); z[i] = p.z(); }
  void set_velocity(std::size_t i, const Vec3& v) { vx[i] = v.x(); vy[i] = v.y(); vz[i] = v.z(); }
  void set_spin(std::size_t i, const Vec3& w) { wx[i] = w.x(); wy[i] = w.y(); wz[i] = w.z(); }

  // Renumbers: new particle k is old particle order[k]. `scratch` is reused.
  void permute(const AlignedVector<std::int32_t>& order, AlignedVector<double>& scratch);

  // Adds sphere i's mass and moment of inertia (2/5 m r^2) from its radius.
  void set_sphere(std::size_t i, const Vec3& position, double r, double density);
};

}  // namespace vt
