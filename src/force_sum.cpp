#include "vibrotriax/force_sum.hpp"

namespace vt {

void sum_forces(Particles& p, const PairContacts& pc, const WallContacts& wc) {
  const std::size_t n = p.size();
  // Raw restrict pointers, so the compiler keeps them in registers.
  const Index *__restrict a_begin = pc.a_begin.data(), *__restrict b_begin = pc.b_begin.data(),
              *__restrict b_slot = pc.b_slot.data(), *__restrict w_begin = wc.particle_begin.data();
  const double *__restrict cfx = pc.fx.data(), *__restrict cfy = pc.fy.data(),
               *__restrict cfz = pc.fz.data();
  const double *__restrict tax = pc.tax.data(), *__restrict tay = pc.tay.data(),
               *__restrict taz = pc.taz.data();
  const double *__restrict tbx = pc.tbx.data(), *__restrict tby = pc.tby.data(),
               *__restrict tbz = pc.tbz.data();
  const double *__restrict wfx = wc.fx.data(), *__restrict wfy = wc.fy.data(),
               *__restrict wfz = wc.fz.data();
  const double *__restrict wtx = wc.tx.data(), *__restrict wty = wc.ty.data(),
               *__restrict wtz = wc.tz.data();
  double *__restrict fx_out = p.fx.data(), *__restrict fy_out = p.fy.data(),
         *__restrict fz_out = p.fz.data();
  double *__restrict tx_out = p.tx.data(), *__restrict ty_out = p.ty.data(),
         *__restrict tz_out = p.tz.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    // As "a" the slots are contiguous and the force on a is minus the stored one.
    for (Index c = a_begin[i]; c < a_begin[i + 1]; ++c) {
      fx -= cfx[c];
      fy -= cfy[c];
      fz -= cfz[c];
      tx += tax[c];
      ty += tay[c];
      tz += taz[c];
    }
    for (Index s = b_begin[i]; s < b_begin[i + 1]; ++s) {
      const Index c = b_slot[s];
      fx += cfx[c];
      fy += cfy[c];
      fz += cfz[c];
      tx += tbx[c];
      ty += tby[c];
      tz += tbz[c];
    }
    for (Index c = w_begin[i]; c < w_begin[i + 1]; ++c) {
      fx += wfx[c];
      fy += wfy[c];
      fz += wfz[c];
      tx += wtx[c];
      ty += wty[c];
      tz += wtz[c];
    }
    fx_out[i] = fx;
    fy_out[i] = fy;
    fz_out[i] = fz;
    tx_out[i] = tx;
    ty_out[i] = ty;
    tz_out[i] = tz;
  }
}

}  // namespace vt
