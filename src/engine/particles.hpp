// Sphere state in structure-of-arrays form: one contiguous aligned array per
// component, so the contact kernel and the integrator stream through memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <numbers>

#include <Eigen/Core>

#include "base/aligned_vector.hpp"

namespace vt {

using Vec3 = Eigen::Vector3d;

// A sphere's mass and moment of inertia (2/5 m r^2), in the one order of
// operations every caller uses, so that all of them get the same bits.
inline double sphere_mass(double density, double r) {
  return density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
}
inline double sphere_inertia(double mass, double r) { return 0.4 * mass * r * r; }

struct Particles {
  // Positions at integer steps, velocities and spins at half steps (leapfrog).
  AlignedVector<double> x, y, z;
  AlignedVector<double> vx, vy, vz;
  AlignedVector<double> wx, wy, wz;
  // (Contact forces and torques are not stored: force_sum.hpp.)
  AlignedVector<double> radius;
  // All spheres are of one material (docs/model.md section 2), so a sphere's mass and moment
  // of inertia follow from its radius: computed where needed rather than
  // stored and streamed.
  double density = 0.0;
  // Stable identity (input order); storage order may change when reordering.
  // 32 bits, as the storage indices (files keep 64).
  AlignedVector<std::int32_t> id;

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);

  Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Vec3 spin(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
  double mass(std::size_t i) const { return sphere_mass(density, radius[i]); }
  double inertia(std::size_t i) const { return sphere_inertia(mass(i), radius[i]); }
  void set_position(std::size_t i, const Vec3& p) { x[i] = p.x(); y[i] = p.y(); z[i] = p.z(); }
  void set_velocity(std::size_t i, const Vec3& v) { vx[i] = v.x(); vy[i] = v.y(); vz[i] = v.z(); }
  void set_spin(std::size_t i, const Vec3& w) { wx[i] = w.x(); wy[i] = w.y(); wz[i] = w.z(); }

  // Renumbers: new particle k is old particle order[k]. `scratch` is reused.
  void permute(const AlignedVector<std::int32_t>& order, AlignedVector<double>& scratch);

  void set_sphere(std::size_t i, const Vec3& position, double r) {
    set_position(i, position);
    radius[i] = r;
  }
};

// The largest radius (0 without particles).
inline double largest_radius(const Particles& p) {
  double r = 0.0;
  for (const double ri : p.radius) r = ri > r ? ri : r;
  return r;
}

// The mean diameter d of the field's dimensionless groups (0 without particles).
inline double mean_diameter(const Particles& p) {
  double diameters = 0.0;
  for (const double ri : p.radius) diameters += 2.0 * ri;
  return p.size() > 0 ? diameters / static_cast<double>(p.size()) : 0.0;
}

}  // namespace vt
