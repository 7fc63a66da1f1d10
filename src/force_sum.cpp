#include "vibrotriax/force_sum.hpp"

namespace vt {

// Not vectorised: the loops run over a particle's few slots (about 3 per
// side), and GCC's vectorised versions of them, with their trip-count
// dispatch, measured 3 to 6 % slower over the whole step than plain loops.
__attribute__((optimize("no-tree-vectorize"))) void sum_forces(Particles& p, const PairContacts& pc, const WallContacts& wc, std::size_t begin,
                std::size_t end) {
  // Raw restrict pointers, so the compiler keeps them in registers.
  const Index *__restrict a_begin = pc.a_begin.data(), *__restrict b_begin = pc.b_begin.data(),
              *__restrict b_slot = pc.b_slot.data(), *__restrict w_begin = wc.particle_begin.data();
  const double *__restrict cfx = pc.fx.data(), *__restrict cfy = pc.fy.data(),
               *__restrict cfz = pc.fz.data();
  const double *__restrict cmx = pc.mx.data(), *__restrict cmy = pc.my.data(),
               *__restrict cmz = pc.mz.data(), *__restrict cu = pc.overlap.data();
  const double *__restrict wfx = wc.fx.data(), *__restrict wfy = wc.fy.data(),
               *__restrict wfz = wc.fz.data();
  const double *__restrict wmx = wc.mx.data(), *__restrict wmy = wc.my.data(),
               *__restrict wmz = wc.mz.data(), *__restrict wu = wc.overlap.data();
  const double* __restrict radius = p.radius.data();
  double *__restrict fx_out = p.fx.data(), *__restrict fy_out = p.fy.data(),
         *__restrict fz_out = p.fz.data();
  double *__restrict tx_out = p.tx.data(), *__restrict ty_out = p.ty.data(),
         *__restrict tz_out = p.tz.data();
  for (std::size_t i = begin; i < end; ++i) {
    const double r = radius[i];
    double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    // As "a" the slots are contiguous and the force on a is minus the stored
    // one; the torque is the lever arm r - u/2 times the slot's moment.
    for (Index c = a_begin[i]; c < a_begin[i + 1]; ++c) {
      const double l = r - 0.5 * cu[c];
      fx -= cfx[c];
      fy -= cfy[c];
      fz -= cfz[c];
      tx += l * cmx[c];
      ty += l * cmy[c];
      tz += l * cmz[c];
    }
    for (Index s = b_begin[i]; s < b_begin[i + 1]; ++s) {
      const Index c = b_slot[s];
      const double l = r - 0.5 * cu[c];
      fx += cfx[c];
      fy += cfy[c];
      fz += cfz[c];
      tx += l * cmx[c];
      ty += l * cmy[c];
      tz += l * cmz[c];
    }
    for (Index c = w_begin[i]; c < w_begin[i + 1]; ++c) {
      const double l = r - 0.5 * wu[c];
      fx += wfx[c];
      fy += wfy[c];
      fz += wfz[c];
      tx += l * wmx[c];
      ty += l * wmy[c];
      tz += l * wmz[c];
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
