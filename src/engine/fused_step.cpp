#include "engine/fused_step.hpp"

#include <algorithm>

#include "base/thread_share.hpp"

namespace vt {

// How many blocks the loop runs ahead before it finishes them: finishing
// each block as soon as it is ready interleaves the sum's reads with the
// loop's streams more finely than the hardware prefetchers follow (at 10^6
// spheres, 1.08x the two passes one block at a time, 1.12x at 4 to 16:
// perf/EXPERIMENTS.md). 16 blocks, 4096 spheres, keep their slots' results
// (about 0.7 MB) in L2 until the sum reads them.
constexpr std::size_t kBatch = 16;

std::size_t fused_pair_forces_and_integration(Particles& p, PairContacts& pc,
                                              const WallContacts& wc, const CellBounds& box,
                                              double friction, double dt, double local_damping,
                                              StepDissipation& dissipation, PairLoads loads,
                                              std::uint8_t* integrated) {
  constexpr std::size_t slot_block = StepDissipation::kBlock, particle_block = ForceBlock::capacity;
  const ItemRange mine = thread_share(pc.size(), slot_block);
  static_assert(kReachBlock == particle_block);
  const Index *__restrict a_begin = pc.a_begin.data(), *__restrict b_reach = pc.b_reach.data();
  const std::size_t n = p.size(), blocks = (n + particle_block - 1) / particle_block;
  const auto first_slot = [&](std::size_t k) { return as_size(a_begin[std::min(n, k * particle_block)]); };
  // The thread's blocks: those whose own slots begin in its share (a block
  // without slots at a share's end belongs to the next) and end in it.
  // The first is the first block at or past the first particle whose slots
  // begin at or after mine.begin (a_begin is sorted).
  const auto first_particle = static_cast<std::size_t>(
      std::lower_bound(a_begin, a_begin + n + 1, static_cast<Index>(mine.begin)) - a_begin);
  std::size_t k = (first_particle + particle_block - 1) / particle_block;
  std::size_t done = mine.begin, bad = 0;  // the loop has done the slots before `done`
  const auto loop_to = [&](std::size_t end) {
    if (end <= done) return;
    compute_pair_forces(pc, p, friction, dt, dissipation, loads, PeriodicImages{}, {done, end});
    done = end;
  };
  // Blocks ready to finish, finished kBatch at a time.
  std::size_t pending[kBatch], count = 0;
  const auto finish = [&] {
    if (count == 0) return;
    // Whole slot blocks, as the block sums are indexed.
    const std::size_t last = first_slot(pending[count - 1] + 1);
    loop_to(std::min(mine.end, (last + slot_block - 1) / slot_block * slot_block));
    for (std::size_t q = 0; q < count; ++q) {
      bad += sum_and_integrate_block(p, pc, wc, box, dt, local_damping, pending[q],
                                     dissipation.damping.data());
      integrated[pending[q]] = 1;
    }
    count = 0;
  };
  for (; k < blocks && first_slot(k) < mine.end; ++k) {
    if (first_slot(k + 1) > mine.end) break;  // its slots run on into the next share: after the barrier
    // Its slots as "b" lie before its own; any before the share are another's.
    if (as_size(b_reach[k]) < mine.begin) continue;
    pending[count++] = k;
    if (count == kBatch) finish();
  }
  finish();
  loop_to(mine.end);
  return bad;
}

}  // namespace vt
