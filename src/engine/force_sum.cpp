#include "engine/force_sum.hpp"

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

// How many slots of each side the sum takes without a branch (selects): a
// particle has about three as "a" and three as "b" (some six candidate
// partners each), but how many varies from one particle to the next, and
// a loop's exit then costs a mispredicted branch per particle and side. The
// sum was 5 to 8 % slower without (10^3 lattice, Zen 5; 3 and 4 measured
// the same on the reference specimen). Few spheres touch a wall: that loop
// stays a loop. Written out for each side: as one helper over a struct of
// the slot arrays, the sum was 6 % slower (as in the wall kernel, GCC does
// not apply restrict to struct members).
constexpr Index kUnrolled = 3;

namespace {

// Rolling: the slots' rolling torques too (docs/model.md section 2.3), +M on
// a pair's "a", -M on its "b", a wall slot's on its particle, each added
// after that slot's own torque.
template <bool Rolling>
VT_PLAIN_LOOPS void sum_range(const Particles& p, const PairContacts& pc, const WallContacts& wc,
                              std::size_t begin, std::size_t end, ForceBlock& out) {
  // Raw restrict pointers, so the compiler keeps them in registers.
  const Index *__restrict a_begin = pc.a_begin.data(), *__restrict b_begin = pc.b_begin.data(),
              *__restrict w_begin = wc.particle_begin.data();
  // The first kUnrolled slots of each side go without a branch: absent ones
  // read slot 0 and are not kept. Without any pair slot they read a zero of
  // their own instead.
  static constexpr double kNoSlot[1] = {0.0};
  static constexpr Index kNoIndex[1] = {0};
  const bool any = pc.size() > 0;
  const Index* __restrict b_slot = any ? pc.b_slot.data() : kNoIndex;
  const auto slots = [any](const AlignedVector<double>& v) { return any ? v.data() : kNoSlot; };
  const double *__restrict cfx = slots(pc.fx), *__restrict cfy = slots(pc.fy),
               *__restrict cfz = slots(pc.fz);
  const double *__restrict cmx = slots(pc.mx), *__restrict cmy = slots(pc.my),
               *__restrict cmz = slots(pc.mz), *__restrict pair_overlap = slots(pc.overlap);
  const double *__restrict wfx = wc.fx.data(), *__restrict wfy = wc.fy.data(),
               *__restrict wfz = wc.fz.data();
  const double *__restrict wmx = wc.mx.data(), *__restrict wmy = wc.my.data(),
               *__restrict wmz = wc.mz.data(), *__restrict wall_overlap = wc.overlap.data();
  const double *__restrict rx = Rolling ? slots(pc.mrx) : nullptr,
               *__restrict ry = Rolling ? slots(pc.mry) : nullptr,
               *__restrict rz = Rolling ? slots(pc.mrz) : nullptr;
  const double *__restrict wrx = Rolling ? wc.mrx.data() : nullptr,
               *__restrict wry = Rolling ? wc.mry.data() : nullptr,
               *__restrict wrz = Rolling ? wc.mrz.data() : nullptr;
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
    const Index a_first = a_begin[i], a_end = a_begin[i + 1];
    for (Index k = 0; k < kUnrolled; ++k) {
      const bool present = a_first + k < a_end;
      const Index c = present ? a_first + k : 0;
      const double l = std::fma(-0.5, pair_overlap[c], r);
      fx = present ? fx - cfx[c] : fx;
      fy = present ? fy - cfy[c] : fy;
      fz = present ? fz - cfz[c] : fz;
      tx = present ? std::fma(l, cmx[c], tx) : tx;
      ty = present ? std::fma(l, cmy[c], ty) : ty;
      tz = present ? std::fma(l, cmz[c], tz) : tz;
      if constexpr (Rolling) {
        tx = present ? tx + rx[c] : tx;
        ty = present ? ty + ry[c] : ty;
        tz = present ? tz + rz[c] : tz;
      }
    }
    for (Index c = a_first + kUnrolled; c < a_end; ++c) {
      const double l = std::fma(-0.5, pair_overlap[c], r);
      fx -= cfx[c];
      fy -= cfy[c];
      fz -= cfz[c];
      tx = std::fma(l, cmx[c], tx);
      ty = std::fma(l, cmy[c], ty);
      tz = std::fma(l, cmz[c], tz);
      if constexpr (Rolling) {
        tx += rx[c];
        ty += ry[c];
        tz += rz[c];
      }
    }
    const Index b_first = b_begin[i], b_end = b_begin[i + 1];
    for (Index k = 0; k < kUnrolled; ++k) {
      const bool present = b_first + k < b_end;
      const Index c = b_slot[present ? b_first + k : 0];
      const double l = std::fma(-0.5, pair_overlap[c], r);
      fx = present ? fx + cfx[c] : fx;
      fy = present ? fy + cfy[c] : fy;
      fz = present ? fz + cfz[c] : fz;
      tx = present ? std::fma(l, cmx[c], tx) : tx;
      ty = present ? std::fma(l, cmy[c], ty) : ty;
      tz = present ? std::fma(l, cmz[c], tz) : tz;
      if constexpr (Rolling) {
        tx = present ? tx - rx[c] : tx;
        ty = present ? ty - ry[c] : ty;
        tz = present ? tz - rz[c] : tz;
      }
    }
    for (Index s = b_first + kUnrolled; s < b_end; ++s) {
      const Index c = b_slot[s];
      const double l = std::fma(-0.5, pair_overlap[c], r);
      fx += cfx[c];
      fy += cfy[c];
      fz += cfz[c];
      tx = std::fma(l, cmx[c], tx);
      ty = std::fma(l, cmy[c], ty);
      tz = std::fma(l, cmz[c], tz);
      if constexpr (Rolling) {
        tx -= rx[c];
        ty -= ry[c];
        tz -= rz[c];
      }
    }
    for (Index c = w_begin[i]; c < w_begin[i + 1]; ++c) {
      const double l = std::fma(-0.5, wall_overlap[c], r);
      fx += wfx[c];
      fy += wfy[c];
      fz += wfz[c];
      tx = std::fma(l, wmx[c], tx);
      ty = std::fma(l, wmy[c], ty);
      tz = std::fma(l, wmz[c], tz);
      if constexpr (Rolling) {
        tx += wrx[c];
        ty += wry[c];
        tz += wrz[c];
      }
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

}  // namespace

void sum_forces(const Particles& p, const PairContacts& pc, const WallContacts& wc,
                std::size_t begin, std::size_t end, ForceBlock& out) {
  // Before the first neighbour build there are no slots, so no forces.
  if (pc.a_begin.size() != p.size() + 1 || wc.particle_begin.size() != p.size() + 1) {
    for (double* f : {out.fx, out.fy, out.fz, out.tx, out.ty, out.tz})
      std::fill(f, f + (end - begin), 0.0);
    return;
  }
  if (pc.law.rolling())
    sum_range<true>(p, pc, wc, begin, end, out);
  else
    sum_range<false>(p, pc, wc, begin, end, out);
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
