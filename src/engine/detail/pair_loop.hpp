// The contact law's per-slot arithmetic and the pair-slot loop, shared by
// the two builds of that loop (contact_kernel.cpp, pair_loop_gathers.cpp)
// and by the wall loop.
//
// Everything here has internal linkage on purpose: each including file gets
// its own copy, compiled with that file's flags. As ordinary inline
// functions the linker would keep one of the two and silently drop the
// other build.
#pragma once

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "base/thread_share.hpp"
#include "engine/contact_kernel.hpp"
#include "engine/detail/sorted_gather.hpp"

namespace vt {

namespace {

// The new tangential force and the normal force of a slot, the total force
// F on "b" and its torque per lever arm -n x F_t (what the slot stores);
// its dashpot's force c_n v_n (0 where open) and v_n, for the ledger; and
// mu |F_n| times the excess of the trial force over it, |F_trial| - mu |F_n|
// (N^2), which is k_t times the step's slip: what the slider dissipates
// over k_t.
struct ContactForce {
  double ftx, fty, ftz, fn;
  double fx, fy, fz, mx, my, mz;
  double dashpot, vn, friction;
};

// The contact law (docs/model.md section 2) once the geometry is known, shared by pair and
// wall slots: the relative velocity at the contact point of "b" with
// respect to "a", the unit normal n from a to b, the overlap. Straight-line
// scalar code with selects instead of branches, so that the compiler
// vectorises the loops that call it.
inline ContactForce contact_force(double nx, double ny, double nz, double overlap,
                                  double vrx, double vry, double vrz, double spin_n,
                                  double kn, double kt, double cn, double friction, double dt,
                                  double ftx, double fty, double ftz) {
  const double vn = vrx * nx + vry * ny + vrz * nz;     // positive when separating
  const double dashpot = cn * vn;
  const double fn = kn * overlap - dashpot;
  // Rotate the stored force with the contact plane: drop its normal part,
  // then turn it by the pair's mean spin about n over the step (Yade's
  // ScGeom::rotate, first order).
  const double ft_n = ftx * nx + fty * ny + ftz * nz;
  ftx -= ft_n * nx;
  fty -= ft_n * ny;
  ftz -= ft_n * nz;
  const double angle = 0.5 * dt * spin_n;
  const double rx = ftx + angle * (ny * ftz - nz * fty);
  const double ry = fty + angle * (nz * ftx - nx * ftz);
  const double rz = ftz + angle * (nx * fty - ny * ftx);
  // Increment by the tangential displacement at the contact point.
  const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
  ftx = rx - kt * dt * vtx;
  fty = ry - kt * dt * vty;
  ftz = rz - kt * dt * vtz;
  // Coulomb: scale back onto mu |F_n| when exceeded (an open slot's F_n is
  // zero, and so its limit: its F_t is dropped below anyway).
  const double touching = overlap > 0.0 ? 1.0 : 0.0;
  const double fn_touching = fn * touching;
  const double ft_sq = ftx * ftx + fty * fty + ftz * ftz;
  const double limit = friction * std::abs(fn_touching);
  const bool sliding = ft_sq > limit * limit;
  const double ft_norm = std::sqrt(ft_sq);
  const double scale = sliding ? limit / ft_norm : 1.0;
  // What the slider dissipates (ContactForce). An opening contact also
  // drops its tangential spring's energy; at |F_t| <= mu |F_n|, with F_n only
  // the dashpot's there, that is some 1e-10 J each, below what the ledger
  // resolves, and left out of the loop.
  const double friction_loss = sliding ? limit * (ft_norm - limit) : 0.0;
  // Multiplying by the mask (not branching) also drops the state of open slots.
  const double gx = ftx * scale * touching, gy = fty * scale * touching,
               gz = ftz * scale * touching;
  // Torques from the branch vectors: only F_t has a moment; on a the force
  // is -F at la n, on b it is F at -lb n, both giving -l (n x F_t). The
  // per-particle sum multiplies by l.
  return {gx, gy, gz, fn_touching,
          fn_touching * nx + gx, fn_touching * ny + gy, fn_touching * nz + gz,
          nz * gy - ny * gz, nx * gz - nz * gx, ny * gx - nx * gy,
          dashpot * touching, vn, friction_loss};
}

// The last step's dashpot force against v_n centred on that step, the mean
// of its v_n (the stored force over c_n) and this step's, times 2: the
// dashpot's work in leapfrog's own terms (energy_ledger.hpp), summed per
// block and halved with dt there.
inline double dashpot_work(double previous, double inv_cn, double vn) {
  return previous * std::fma(previous, inv_cn, vn);
}

// 1 / k, or 0 without that spring or dashpot (then nothing slips, or no
// dashpot force was stored).
inline double inverse(double k) { return k > 0.0 ? 1.0 / k : 0.0; }

// GCC deletes calls to a function it finds pure, and to GCC a function of
// prefetches is pure: noipa keeps it from looking (clang keeps the calls).
#if defined(__GNUC__) && !defined(__clang__)
#define VT_KEEP_CALLS __attribute__((noipa))
#else
#define VT_KEEP_CALLS __attribute__((noinline))
#endif

// Into the cache ahead of the pair loop (PairLoads::gathers_prefetching):
// the first Members of the arrays the loop reads per particle (`values`,
// the kinematics and, unless all alike, the radii) for the farthest partner
// of particles [from, to), the "b" of each one's last slot (its slots are
// sorted by b). In cell order that partner is a layer of cells ahead: in a
// large specimen a stream the hardware prefetchers lose among the loop's
// thirty others, so each of its loads waited on memory. One call per block
// of slots; test Build.PairLoopKeepsItsPrefetches checks that the prefetch
// instructions are in the library.
template <std::size_t Members>
VT_KEEP_CALLS void prefetch_farthest_partners(const PairContacts& pc, std::size_t particles,
                                              const double* const* values, std::size_t from,
                                              std::size_t to) {
  if (pc.a_begin.size() != particles + 1) return;  // no CSR (slots built by hand)
  const Index *__restrict a_begin = pc.a_begin.data(), *__restrict b = pc.b.data();
  to = std::min(to, particles);
  for (std::size_t i = from; i < to; ++i) {
    if (a_begin[i + 1] == a_begin[i]) continue;
    const std::size_t j = as_size(b[a_begin[i + 1] - 1]);
    for (std::size_t m = 0; m < Members; ++m) __builtin_prefetch(values[m] + j, 0, 3);
  }
}

// How far ahead of the loop prefetch_farthest_partners works: about 64
// slots (10 to 40 particles measured the same at 10^6).
constexpr std::size_t kPrefetchAhead = 21;

// AllAlike: the spheres share one radius and the slots one set of
// constants (contacts.hpp), read as scalars instead of per slot.
// YadeDashpot: the dashpot acts on Yade's incident velocity, v_n scaled by
// (R_a + R_b) / (R_a + R_b - u_n) (ScGeom::getIncidentVel with
// avoidGranularRatcheting, Yade's default). The ledger still reads the
// stored force over c_n as v_n: a bias of that factor minus 1 (below 2 %
// in a fast compaction) on the dashpot's work, in that mode only.
template <bool AllAlike, bool YadeDashpot>
void pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                 ItemRange slots, bool prefetch, double* viscous_blocks,
                 double* friction_blocks) {
  const Index* __restrict a = pc.a.data();
  const Index* __restrict b = pc.b.data();
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const double *__restrict vx = p.vx.data(), *__restrict vy = p.vy.data(),
               *__restrict vz = p.vz.data();
  const double *__restrict wx = p.wx.data(), *__restrict wy = p.wy.data(),
               *__restrict wz = p.wz.data();
  const double* __restrict radius = p.radius.data();
  constexpr std::size_t block = StepDissipation::kBlock;
  // The "a" ends' kinematics (and radii), read through the sorted index a
  // block at a time (sorted_gather.hpp) where that is faster: then slot c's
  // are at a_end[m][c - first], and the loop loads them as vectors.
  constexpr std::size_t a_members = AllAlike ? 9 : 10;  // the radius last
  alignas(64) double a_end[a_members][block];
  const double* const a_values[10] = {x, y, z, vx, vy, vz, wx, wy, wz, radius};
  const auto a_side = [&](std::size_t m) -> const double* {
    return kSortedGatherPermutes ? a_end[m] : a_values[m];
  };
  const double *__restrict xa = a_side(0), *__restrict ya = a_side(1), *__restrict za = a_side(2);
  const double *__restrict vxa = a_side(3), *__restrict vya = a_side(4), *__restrict vza = a_side(5);
  const double *__restrict wxa = a_side(6), *__restrict wya = a_side(7), *__restrict wza = a_side(8);
  const double* __restrict radius_a = AllAlike ? radius : a_side(9);
  // Slot c's "a" end: its place in a_end, or its particle.
  using AEnd = std::conditional_t<kSortedGatherPermutes, std::size_t, Index>;
  const double *__restrict kn = pc.kn.data(), *__restrict cn = pc.cn.data();
  const AlikeConstants alike = pc.alike.value_or(AlikeConstants{});
  const double kt_per_kn = pc.tangential_ratio;
  const double inv_kt = inverse(kt_per_kn * alike.kn);
  const double inv_cn = inverse(alike.cn);
  float* __restrict dashpot = pc.dashpot.data();
  double *__restrict ftx = pc.ftx.data(), *__restrict fty = pc.fty.data(),
         *__restrict ftz = pc.ftz.data();
  double* __restrict overlap_out = pc.overlap.data();
  double *__restrict fx = pc.fx.data(), *__restrict fy = pc.fy.data(), *__restrict fz = pc.fz.data();
  double *__restrict mx_out = pc.mx.data(), *__restrict my_out = pc.my.data(),
         *__restrict mz_out = pc.mz.data();
  for (std::size_t first = slots.begin; first < slots.end; first += block) {
    const std::size_t last = std::min(slots.end, first + block);
    double viscous = 0.0, friction_loss = 0.0;
    if (prefetch)
      prefetch_farthest_partners<a_members>(pc, p.size(), a_values,
                                            as_size(a[first]) + kPrefetchAhead,
                                            as_size(a[last - 1]) + 1 + kPrefetchAhead);
    if constexpr (kSortedGatherPermutes) gather_sorted(a, first, last, p.size(), a_values, a_end);
#pragma omp simd reduction(+ : viscous, friction_loss)
    for (std::size_t c = first; c < last; ++c) {
      const AEnd i = kSortedGatherPermutes ? static_cast<AEnd>(c - first) : static_cast<AEnd>(a[c]);
      const Index j = b[c];
      const double ra = AllAlike ? alike.radius : radius_a[i], rb = AllAlike ? alike.radius : radius[j];
      const double kn_c = AllAlike ? alike.kn : kn[c], cn_c = AllAlike ? alike.cn : cn[c];
      const double dx = x[j] - xa[i], dy = y[j] - ya[i], dz = z[j] - za[i];
      const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double inv = 1.0 / distance;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
      const double overlap = ra + rb - distance;
      // Branch lengths from each centre to the contact point.
      const double la = ra - 0.5 * overlap, lb = rb - 0.5 * overlap;
      // Contact-point velocities: v_a + w_a x (la n) and v_b + w_b x (-lb n).
      const double cax = wya[i] * nz - wza[i] * ny, cay = wza[i] * nx - wxa[i] * nz,
                   caz = wxa[i] * ny - wya[i] * nx;
      const double cbx = wy[j] * nz - wz[j] * ny, cby = wz[j] * nx - wx[j] * nz,
                   cbz = wx[j] * ny - wy[j] * nx;
      const double vrx = (vx[j] - lb * cbx) - (vxa[i] + la * cax);
      const double vry = (vy[j] - lb * cby) - (vya[i] + la * cay);
      const double vrz = (vz[j] - lb * cbz) - (vza[i] + la * caz);
      const double spin_n = (wxa[i] + wx[j]) * nx + (wya[i] + wy[j]) * ny + (wza[i] + wz[j]) * nz;

      const double kt_c = kt_per_kn * kn_c;
      const double cn_v = YadeDashpot ? cn_c * ((ra + rb) / (ra + rb - overlap)) : cn_c;
      const ContactForce f = contact_force(nx, ny, nz, overlap, vrx, vry, vrz, spin_n, kn_c,
                                           kt_c, cn_v, friction, dt, ftx[c], fty[c], ftz[c]);
      ftx[c] = f.ftx;
      fty[c] = f.fty;
      ftz[c] = f.ftz;
      overlap_out[c] = overlap;
      fx[c] = f.fx;
      fy[c] = f.fy;
      fz[c] = f.fz;
      mx_out[c] = f.mx;
      my_out[c] = f.my;
      mz_out[c] = f.mz;
      viscous += dashpot_work(dashpot[c], AllAlike ? inv_cn : inverse(cn_c), f.vn);
      dashpot[c] = static_cast<float>(f.dashpot);
      // Alike slots share k_t: divided once per block.
      friction_loss += AllAlike ? f.friction : f.friction * inverse(kt_c);
    }
    viscous_blocks[first / block] = 0.5 * dt * viscous;
    friction_blocks[first / block] = AllAlike ? friction_loss * inv_kt : friction_loss;
  }
}

// The pair loop for these slots, with the template arguments the slots ask for.
void pair_loop(PairContacts& pc, const Particles& p, double friction, double dt, ItemRange slots,
               bool prefetch, double* viscous_blocks, double* friction_blocks) {
  const auto loop = pc.yade_dashpot ? (pc.alike ? pair_forces<true, true> : pair_forces<false, true>)
                                    : (pc.alike ? pair_forces<true, false> : pair_forces<false, false>);
  loop(pc, p, friction, dt, slots, prefetch, viscous_blocks, friction_blocks);
}

}  // namespace

// The same loop built with hardware gathers (pair_loop_gathers.cpp).
void pair_loop_with_gathers(PairContacts& pc, const Particles& p, double friction, double dt,
                            ItemRange slots, bool prefetch, double* viscous_blocks,
                            double* friction_blocks);

}  // namespace vt
