// The pair loop built a second time, with hardware gathers: CMakeLists.txt
// gives this file alone GCC's use_gather tuning, which the rest of the
// library turns off. compute_pair_forces picks the build (contact_kernel.hpp).
#include "engine/detail/pair_loop.hpp"

namespace vt {

void pair_loop_with_gathers(PairContacts& pc, const Particles& p, double friction, double dt,
                            ItemRange slots, bool prefetch, double* viscous_blocks,
                            double* friction_blocks, double* rolling_blocks) {
  pair_loop(pc, p, friction, dt, slots, prefetch, viscous_blocks, friction_blocks,
            rolling_blocks);
}

}  // namespace vt
