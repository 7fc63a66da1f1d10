// The pair loop built a second time, with hardware gathers: CMakeLists.txt
// gives this file alone GCC's use_gather tuning, which the rest of the
// library turns off. compute_pair_forces picks the build (contact_kernel.hpp).
#include "engine/detail/pair_loop.hpp"

namespace vt {

void pair_loop_with_gathers(PairContacts& pc, const Particles& p, double friction, double dt,
                            ItemRange slots, bool prefetch, const PairLoopSums& sums,
                            const PeriodicImages& images) {
  pair_loop(pc, p, friction, dt, slots, prefetch, sums, images);
}

}  // namespace vt
