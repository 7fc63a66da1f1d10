// The pair loop with the force sum and the integration fused behind it: the
// blocks of 256 particles are summed and integrated soon after the loop has
// done their slots, 16 blocks at a time, while their results and the
// particles' kinematics are still in cache, instead of in a second pass
// that reads them back from memory (perf/EXPERIMENTS.md, 2026-12-24).
//
// It is safe because slots are sorted by their "a" end, with a < b: once
// the loop is past particle j's own slots, no later slot reads j, and j's
// slots as "b" are all behind. A block is done in the loop when all its
// slots, as "a" and as "b", are the calling thread's; the others (those
// near the start of another thread's share) are left for
// sum_and_integrate after a barrier. Each block is summed and integrated by
// the same code either way, so the results are bitwise those of the two
// passes, for any thread count. The wall slots must be done before.
#pragma once

#include <cstddef>
#include <cstdint>

#include "engine/contact_kernel.hpp"
#include "engine/integrator.hpp"

namespace vt {

// Whether the step fuses (by_size: from kFusedSlots pair slots on, where
// the slots' results no longer fit in L3 between the two passes: on the
// lattice 1.12x at 10^6 spheres, 0.97 to 1.0x at 10^5; perf/README.md,
// "Measured choices").
enum class StepFusion { by_size, never, always };
constexpr std::size_t kFusedSlots = 393'216;  // 6 x 2^16: ~130,000 spheres

// Work-shared as the kernels: the calling thread's share of the pair slots,
// and the particle blocks it can finish in the loop, each marked in
// `integrated` (one flag per block, zero before the call). Returns how
// many of those particles are not finite or outside the cell.
std::size_t fused_pair_forces_and_integration(Particles& p, PairContacts& pc,
                                              const WallContacts& wc, const CellBounds& box,
                                              double friction, double dt, double local_damping,
                                              StepDissipation& dissipation, PairLoads loads,
                                              std::uint8_t* integrated);

}  // namespace vt
