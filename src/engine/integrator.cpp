#include "engine/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "base/thread_share.hpp"
#include "engine/energy_ledger.hpp"
#include "engine/force_sum.hpp"

namespace vt {

static_assert(StepDissipation::kBlock == ForceBlock::capacity,
              "the damping work is summed per ForceBlock: one block each");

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

double hertz_critical_time_step(const Particles& p, double young, double poisson) {
  const double shear = young / (2.0 * (1.0 + poisson));
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    const double density = p.mass(i) / (4.0 / 3.0 * std::numbers::pi * r * r * r);
    dt = std::min(dt, std::numbers::pi * r * std::sqrt(density / shear) /
                          (0.1631 * poisson + 0.8766));
  }
  return 0.2 * dt;
}

namespace {

inline double damped(double accel, double velocity, double dt, double d) {
  const double v_mid = velocity + 0.5 * dt * accel;
  const double s = accel * v_mid > 0.0 ? 1.0 : (accel * v_mid < 0.0 ? -1.0 : 0.0);
  return accel * (1.0 - d * s);
}

// Advances one velocity component by its damped acceleration and returns
// twice the power local damping takes out of it, per unit of mass: the
// damping force (a - a_damped) against the velocity at the step's middle,
// (v_old + v_new) / 2 (energy_ledger.hpp).
inline double kick(double& velocity, double accel, double dt, double d) {
  const double damped_accel = damped(accel, velocity, dt, d);
  const double before = velocity;
  velocity += dt * damped_accel;
  return (accel - damped_accel) * (before + velocity);
}

// Integrates particles [begin, end) from the forces the sum just wrote into
// `f` (particle i at f.fx[i - begin]). Counts the particles that are not
// finite or outside the cell into `bad`; returns the work local damping took
// out, J.
// Periodic: the centres are also carried by the box's affine field over the
// step, x += dt L (x - centre), as the faces are (periodic_cell.cpp), the
// stored velocities being the fluctuations; no bound but finiteness is
// checked, and the block's kinetic sums m u_k^2 go to kinetic[0..2].
template <bool Periodic>
double integrate(Particles& p, const ForceBlock& f, const CellBounds& box, double dt, double d,
                 std::size_t begin, std::size_t end, std::size_t& bad, double* kinetic) {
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
  const double gx = box.stretch[0], gy = box.stretch[1], gz = box.stretch[2];
  const double cx = box.centre[0], cy = box.centre[1], cz = box.centre[2];
  const std::size_t count = end - begin;
  double outside = 0.0, damping = 0.0, kinetic_x = 0.0, kinetic_y = 0.0, kinetic_z = 0.0;
#pragma omp simd reduction(+ : outside, damping, kinetic_x, kinetic_y, kinetic_z)
  for (std::size_t i = 0; i < count; ++i) {
    const double mass = sphere_mass(density, radius[i]);
    const double inertia = sphere_inertia(mass, radius[i]);
    const double inv_m = 1.0 / mass, inv_i = 1.0 / inertia;
    const double translation = kick(vx[i], fx[i] * inv_m, dt, d) +
                               kick(vy[i], fy[i] * inv_m, dt, d) +
                               kick(vz[i], fz[i] * inv_m, dt, d);
    const double rotation = kick(wx[i], tx[i] * inv_i, dt, d) + kick(wy[i], ty[i] * inv_i, dt, d) +
                            kick(wz[i], tz[i] * inv_i, dt, d);
    damping += mass * translation + inertia * rotation;
    if constexpr (Periodic) {
      const double ox = x[i], oy = y[i], oz = z[i];
      x[i] = ox + dt * vx[i] + gx * (ox - cx);
      y[i] = oy + dt * vy[i] + gy * (oy - cy);
      z[i] = oz + dt * vz[i] + gz * (oz - cz);
      kinetic_x += mass * (vx[i] * vx[i]);
      kinetic_y += mass * (vy[i] * vy[i]);
      kinetic_z += mass * (vz[i] * vz[i]);
      const bool finite = std::isfinite(x[i] + y[i] + z[i]) && std::isfinite(wx[i] + wy[i] + wz[i]);
      outside += finite ? 0.0 : 1.0;
    } else {
      x[i] += dt * vx[i];
      y[i] += dt * vy[i];
      z[i] += dt * vz[i];
      // Written so that NaN fails the test too.
      const bool inside = x[i] >= xlo && x[i] <= xhi && y[i] >= ylo && y[i] <= yhi &&
                          z[i] >= zlo && z[i] <= zhi && std::isfinite(wx[i] + wy[i] + wz[i]);
      outside += inside ? 0.0 : 1.0;
    }
  }
  if constexpr (Periodic) {
    kinetic[0] = kinetic_x;
    kinetic[1] = kinetic_y;
    kinetic[2] = kinetic_z;
  }
  bad += static_cast<std::size_t>(outside);
  return 0.5 * dt * damping;
}

}  // namespace

CellBounds CellBounds::of(const Cell& cell, double dt) {
  CellBounds box{{cell.low(0), cell.low(1), cell.low(2)},
                 {cell.high(0), cell.high(1), cell.high(2)}};
  box.periodic = cell.periodic;
  if (cell.periodic)
    for (int k = 0; k < 3; ++k) {
      const auto axis = static_cast<std::size_t>(k);
      box.stretch[axis] = dt * cell.velocity_gradient[axis];
      box.centre[axis] = cell.centre(k);
    }
  return box;
}

namespace {

// Block k's sum into `f`, then its integration: the forces stay in L1
// between the two.
inline std::size_t sum_and_integrate_into(ForceBlock& f, Particles& p, const PairContacts& pc,
                                          const WallContacts& wc, const CellBounds& box, double dt,
                                          double local_damping, std::size_t k,
                                          double* damping_blocks, double* kinetic_blocks) {
  const std::size_t first = k * ForceBlock::capacity;
  const std::size_t last = std::min(p.size(), first + ForceBlock::capacity);
  sum_forces(p, pc, wc, first, last, f);
  std::size_t bad = 0;
  damping_blocks[k] =
      box.periodic
          ? integrate<true>(p, f, box, dt, local_damping, first, last, bad, kinetic_blocks + 3 * k)
          : integrate<false>(p, f, box, dt, local_damping, first, last, bad, nullptr);
  return bad;
}

}  // namespace

std::size_t sum_and_integrate_block(Particles& p, const PairContacts& pc, const WallContacts& wc,
                                    const CellBounds& box, double dt, double local_damping,
                                    std::size_t k, double* damping_blocks,
                                    double* kinetic_blocks) {
  ForceBlock f;  // this thread's own, on its stack
  return sum_and_integrate_into(f, p, pc, wc, box, dt, local_damping, k, damping_blocks,
                                kinetic_blocks);
}

std::size_t sum_and_integrate(Particles& p, const PairContacts& pc, const WallContacts& wc,
                              const CellBounds& box, double dt, double local_damping,
                              double* damping_blocks, double* kinetic_blocks,
                              const std::uint8_t* integrated) {
  const ItemRange mine = thread_share(p.size(), ForceBlock::capacity);
  ForceBlock f;
  std::size_t bad = 0;
  // (An empty share may begin at p.size(), inside the last block.)
  for (std::size_t first = mine.begin; first < mine.end; first += ForceBlock::capacity)
    if (const std::size_t k = first / ForceBlock::capacity; integrated == nullptr || integrated[k] == 0)
      bad += sum_and_integrate_into(f, p, pc, wc, box, dt, local_damping, k, damping_blocks,
                                    kinetic_blocks);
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
    for (int k = 0; k < 3 && !cell.periodic; ++k) {
      const double v = (*pos[k])[i];
      if (v < cell.low(k) || v > cell.high(k)) return {i, names[k], v};
    }
  }
  return {p.size(), "", 0.0};
}

}  // namespace vt
