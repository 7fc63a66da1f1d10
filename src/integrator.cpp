#include "vibrotriax/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace vt {

double critical_time_step(const Particles& p, double young) {
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double density = p.mass[i] / (4.0 / 3.0 * std::numbers::pi * p.radius[i] * p.radius[i] * p.radius[i]);
    dt = std::min(dt, p.radius[i] * std::sqrt(density / young));
  }
  return dt;
}

namespace {

inline double damped(double accel, double velocity, double dt, double d) {
  const double v_mid = velocity + 0.5 * dt * accel;
  const double s = accel * v_mid > 0.0 ? 1.0 : (accel * v_mid < 0.0 ? -1.0 : 0.0);
  return accel * (1.0 - d * s);
}

}  // namespace

std::size_t advance(Particles& p, const Cell& cell, double dt, double d) {
  const std::size_t n = p.size();
  const double xlo = cell.low(0), xhi = cell.high(0), ylo = cell.low(1), yhi = cell.high(1),
               zlo = cell.low(2), zhi = cell.high(2);
  std::size_t bad = 0;
#pragma omp parallel for simd schedule(static) reduction(+ : bad)
  for (std::size_t i = 0; i < n; ++i) {
    const double inv_m = 1.0 / p.mass[i], inv_i = 1.0 / p.inertia[i];
    p.vx[i] += dt * damped(p.fx[i] * inv_m, p.vx[i], dt, d);
    p.vy[i] += dt * damped(p.fy[i] * inv_m, p.vy[i], dt, d);
    p.vz[i] += dt * damped(p.fz[i] * inv_m, p.vz[i], dt, d);
    p.wx[i] += dt * damped(p.tx[i] * inv_i, p.wx[i], dt, d);
    p.wy[i] += dt * damped(p.ty[i] * inv_i, p.wy[i], dt, d);
    p.wz[i] += dt * damped(p.tz[i] * inv_i, p.wz[i], dt, d);
    p.x[i] += dt * p.vx[i];
    p.y[i] += dt * p.vy[i];
    p.z[i] += dt * p.vz[i];
    // Written so that NaN fails the test too.
    const bool inside = p.x[i] >= xlo && p.x[i] <= xhi && p.y[i] >= ylo && p.y[i] <= yhi &&
                        p.z[i] >= zlo && p.z[i] <= zhi && std::isfinite(p.wx[i] + p.wy[i] + p.wz[i]);
    bad += inside ? 0 : 1;
  }
  return bad;
}

BadParticle find_bad_particle(const Particles& p, const Cell& cell) {
  const AlignedVector<double>* pos[3] = {&p.x, &p.y, &p.z};
  const char* names[3] = {"x", "y", "z"};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double values[] = {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i],
                             p.wx[i], p.wy[i], p.wz[i], p.fx[i], p.fy[i], p.fz[i]};
    const char* labels[] = {"x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz"};
    for (int q = 0; q < 12; ++q)
      if (!std::isfinite(values[q])) return {i, labels[q], values[q]};
    for (int k = 0; k < 3; ++k) {
      const double v = (*pos[k])[i];
      if (v < cell.low(k) || v > cell.high(k)) return {i, names[k], v};
    }
  }
  return {p.size(), "", 0.0};
}

}  // namespace vt
