#include "vibrotriax/force_sum.hpp"

namespace vt {

void sum_forces(Particles& p, const PairContacts& pc, const WallContacts& wc) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    // As "a" the slots are contiguous and the force on a is minus the stored one.
    for (Index c = pc.a_begin[i]; c < pc.a_begin[i + 1]; ++c) {
      fx -= pc.fx[c];
      fy -= pc.fy[c];
      fz -= pc.fz[c];
      tx += pc.tax[c];
      ty += pc.tay[c];
      tz += pc.taz[c];
    }
    for (Index s = pc.b_begin[i]; s < pc.b_begin[i + 1]; ++s) {
      const Index c = pc.b_slot[s];
      fx += pc.fx[c];
      fy += pc.fy[c];
      fz += pc.fz[c];
      tx += pc.tbx[c];
      ty += pc.tby[c];
      tz += pc.tbz[c];
    }
    for (Index c = wc.particle_begin[i]; c < wc.particle_begin[i + 1]; ++c) {
      fx += wc.fx[c];
      fy += wc.fy[c];
      fz += wc.fz[c];
      tx += wc.tx[c];
      ty += wc.ty[c];
      tz += wc.tz[c];
    }
    p.fx[i] = fx;
    p.fy[i] = fy;
    p.fz[i] = fz;
    p.tx[i] = tx;
    p.ty[i] = ty;
    p.tz[i] = tz;
  }
}

}  // namespace vt
