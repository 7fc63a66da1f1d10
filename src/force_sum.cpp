#include "vibrotriax/force_sum.hpp"

#include <algorithm>
#include <cmath>

namespace vt {

// Not vectorised: the loops run over a particle's few slots (about 3 per
// side), too few for GCC's vectorised versions with their trip-count
// dispatch to pay. (GCC's attribute; clang does not know it, and need not.)
#if defined(__GNUC__) && !defined(__clang__)
#define VT_PLAIN_LOOPS __attribute__((optimize("no-tree-vectorize")))
#else
#define VT_PLAIN_LOOPS
#endif

VT_PLAIN_LOOPS void sum_forces(
    const Particles& p, const PairContacts& pc, const WallContacts& wc, std::size_t begin,
    std::size_t end, ForceBlock& out) {
  // Before the first neighbour build there are no slots, so no forces.
  if (pc.a_begin.size() != p.size() + 1 || wc.particle_begin.size() != p.size() + 1) {
    for (double* f : {out.fx, out.fy, out.fz, out.tx, out.ty, out.tz})
      std::fill(f, f + (end - begin), 0.0);
    return;
  }
  // Raw restrict pointers, so the compiler keeps them in registers.
  const Index *__restrict a_begin = pc.a_begin.data(), *__restrict b_begin = pc.b_begin.data(),
              *__restrict b_slot = pc.b_slot.data(), *__restrict w_begin = wc.particle_begin.data();
  const double *__restrict cfx = pc.fx.data(), *__restrict cfy = pc.fy.data(),
               *__restrict cfz = pc.fz.data();
  const double *__restrict cmx = pc.mx.data(), *__restrict cmy = pc.my.data(),
               *__restrict cmz = pc.mz.data(), *__restrict pair_overlap = pc.overlap.data();
  const double *__restrict wfx = wc.fx.data(), *__restrict wfy = wc.fy.data(),
               *__restrict wfz = wc.fz.data();
  const double *__restrict wmx = wc.mx.data(), *__restrict wmy = wc.my.data(),
               *__restrict wmz = wc.mz.data(), *__restrict wall_overlap = wc.overlap.data();
  const double* __restrict radius = p.radius.data();
  for (std::size_t i = begin; i < end; ++i) {
    const double r = radius[i];
    double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    // As "a" the slots are contiguous and the force on a is minus the stored
    // one; the torque is the lever arm r - u/2 times the slot's moment.
    // Fused multiply-adds, written out: one rounding instead of two, in a
    // loop bound by its operations. As std::fma the bits are the same on
    // every machine (one instruction with hardware FMA, the same correctly
    // rounded result from libm without) and for any thread count (the loops
    // are scalar: no vector body whose remainder could round otherwise, the
    // reason the kernels have none).
    for (Index c = a_begin[i]; c < a_begin[i + 1]; ++c) {
      const double l = std::fma(-0.5, pair_overlap[c], r);
      fx -= cfx[c];
      fy -= cfy[c];
      fz -= cfz[c];
      tx = std::fma(l, cmx[c], tx);
      ty = std::fma(l, cmy[c], ty);
      tz = std::fma(l, cmz[c], tz);
    }
    for (Index s = b_begin[i]; s < b_begin[i + 1]; ++s) {
      const Index c = b_slot[s];
      const double l = std::fma(-0.5, pair_overlap[c], r);
      fx += cfx[c];
      fy += cfy[c];
      fz += cfz[c];
      tx = std::fma(l, cmx[c], tx);
      ty = std::fma(l, cmy[c], ty);
      tz = std::fma(l, cmz[c], tz);
    }
    for (Index c = w_begin[i]; c < w_begin[i + 1]; ++c) {
      const double l = std::fma(-0.5, wall_overlap[c], r);
      fx += wfx[c];
      fy += wfy[c];
      fz += wfz[c];
      tx = std::fma(l, wmx[c], tx);
      ty = std::fma(l, wmy[c], ty);
      tz = std::fma(l, wmz[c], tz);
    }
    const std::size_t k = i - begin;
    out.fx[k] = fx;
    out.fy[k] = fy;
    out.fz[k] = fz;
    out.tx[k] = tx;
    out.ty[k] = ty;
    out.tz[k] = tz;
  }
}

ParticleForces sum_forces(const Particles& p, const PairContacts& pc, const WallContacts& wc) {
  ParticleForces all;
  for (auto* a : {&all.fx, &all.fy, &all.fz, &all.tx, &all.ty, &all.tz}) a->resize(p.size());
  for_each_force_block(p, pc, wc, 0, p.size(),
                       [&](std::size_t first, std::size_t last, const ForceBlock& f) {
                         const std::size_t n = last - first;
                         std::copy_n(f.fx, n, all.fx.data() + first);
                         std::copy_n(f.fy, n, all.fy.data() + first);
                         std::copy_n(f.fz, n, all.fz.data() + first);
                         std::copy_n(f.tx, n, all.tx.data() + first);
                         std::copy_n(f.ty, n, all.ty.data() + first);
                         std::copy_n(f.tz, n, all.tz.data() + first);
                       });
  return all;
}

}  // namespace vt
