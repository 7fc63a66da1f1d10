#include "vibrotriax/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vibrotriax/force_sum.hpp"
#include "vibrotriax/thread_share.hpp"

namespace vt {

double critical_time_step(const Particles& p, double young) {
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    // The density back from the mass, as it was when the particles stored
    // masses: p.density itself can differ in the last bit, and so would dt.
    const double density = p.mass(i) / (4.0 / 3.0 * std::numbers::pi * p.radius[i] * p.radius[i] * p.radius[i]);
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

// Integrates particles [begin, end) from the forces the sum just wrote into
// `f` (particle i at f.fx[i - begin]).
std::size_t integrate(Particles& p, const ForceBlock& f, const CellBounds& box, double dt,
                      double d, std::size_t begin, std::size_t end) {
  // Raw restrict pointers, offset to the block: through the vectors the
  // compiler cannot prove the arrays distinct and falls back to gathers and
  // scatters.
  double *__restrict x = p.x.data() + begin, *__restrict y = p.y.data() + begin,
         *__restrict z = p.z.data() + begin;
  double *__restrict vx = p.vx.data() + begin, *__restrict vy = p.vy.data() + begin,
         *__restrict vz = p.vz.data() + begin;
  double *__restrict wx = p.wx.data() + begin, *__restrict wy = p.wy.data() + begin,
         *__restrict wz = p.wz.data() + begin;
  const double *__restrict fx = f.fx, *__restrict fy = f.fy, *__restrict fz = f.fz;
  const double *__restrict tx = f.tx, *__restrict ty = f.ty, *__restrict tz = f.tz;
  const double* __restrict radius = p.radius.data() + begin;
  const double density = p.density;
  const double xlo = box.low[0], xhi = box.high[0], ylo = box.low[1], yhi = box.high[1],
               zlo = box.low[2], zhi = box.high[2];
  const std::size_t count = end - begin;
  std::size_t bad = 0;
#pragma omp simd reduction(+ : bad)
  for (std::size_t i = 0; i < count; ++i) {
    const double mass = sphere_mass(density, radius[i]);
    const double inv_m = 1.0 / mass, inv_i = 1.0 / sphere_inertia(mass, radius[i]);
    vx[i] += dt * damped(fx[i] * inv_m, vx[i], dt, d);
    vy[i] += dt * damped(fy[i] * inv_m, vy[i], dt, d);
    vz[i] += dt * damped(fz[i] * inv_m, vz[i], dt, d);
    wx[i] += dt * damped(tx[i] * inv_i, wx[i], dt, d);
    wy[i] += dt * damped(ty[i] * inv_i, wy[i], dt, d);
    wz[i] += dt * damped(tz[i] * inv_i, wz[i], dt, d);
    x[i] += dt * vx[i];
    y[i] += dt * vy[i];
    z[i] += dt * vz[i];
    // Written so that NaN fails the test too.
    const bool inside = x[i] >= xlo && x[i] <= xhi && y[i] >= ylo && y[i] <= yhi &&
                        z[i] >= zlo && z[i] <= zhi && std::isfinite(wx[i] + wy[i] + wz[i]);
    bad += inside ? 0 : 1;
  }
  return bad;
}

}  // namespace

CellBounds CellBounds::of(const Cell& cell) {
  return {{cell.low(0), cell.low(1), cell.low(2)}, {cell.high(0), cell.high(1), cell.high(2)}};
}

std::size_t sum_and_integrate(Particles& p, const PairContacts& pc, const WallContacts& wc,
                              const CellBounds& box, double dt, double local_damping) {
  // Block by block, so the forces are still in L1 when the integration reads
  // them; the buffer is this thread's own, on its stack.
  const ItemRange mine = thread_share(p.size(), ForceBlock::capacity);
  std::size_t bad = 0;
  for_each_force_block(p, pc, wc, mine.begin, mine.end,
                       [&](std::size_t first, std::size_t last, const ForceBlock& f) {
                         bad += integrate(p, f, box, dt, local_damping, first, last);
                       });
  return bad;
}

BadParticle find_bad_particle(const Particles& p, const ParticleForces& f, const Cell& cell) {
  const AlignedVector<double>* pos[3] = {&p.x, &p.y, &p.z};
  const char* names[3] = {"x", "y", "z"};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double values[] = {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i],
                             p.wx[i], p.wy[i], p.wz[i], f.fx[i], f.fy[i], f.fz[i]};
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
