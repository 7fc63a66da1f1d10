// The force law applied every step (Yade's Law2) over the dense slot arrays.
#pragma once

#include <array>
#include <cstddef>

#include "base/thread_share.hpp"
#include "engine/contacts.hpp"
#include "engine/energy_ledger.hpp"
#include "engine/particles.hpp"
#include "engine/walls.hpp"

namespace vt {

// Both kernels are work-shared: called by every thread of a parallel region,
// each computes its static share of the slots (thread_share.hpp) and the
// caller places the barrier; called outside one, they do all slots.

// How the pair loop reads the ~18 scattered particle values of each slot
// (the "a" end's 9 by permuted contiguous loads where the CPU has AVX-512,
// sorted_gather.hpp, in every build): by scalar loads, or by hardware
// gathers (one build of the loop each, the same arithmetic, so the same
// bits: tested), and in large specimens with the farthest partner of each
// particle prefetched (detail/pair_loop.hpp), which changes no arithmetic
// either. Gathers and the prefetch cost issue slots that small specimens,
// whose loads hit the cache, spend better on arithmetic; they win once the
// loads wait on memory. `by_size` takes gathers from kGatherSlots on and
// prefetches from kPrefetchSlots on: where each began to win, measured on
// the lattice (perf/README.md, "Measured choices").
enum class PairLoads { by_size, scalar, gathers, gathers_prefetching };
constexpr std::size_t kGatherSlots = 196'608;    // 3 x 2^16: ~65,000 spheres
constexpr std::size_t kPrefetchSlots = 393'216;  // 6 x 2^16: ~130,000 spheres

// A periodic cell as the pair loop reads it (PairContacts::periodic): the
// box lengths, by which the image shifts move a partner, the velocity
// gradient, whose affine velocity L d adds to each contact's, and the
// weight of the dashpots in the servo's stiffness (1/dt, or 0).
struct PeriodicImages {
  std::array<double, 3> length{}, rate{};
  double dashpot_weight = 0.0;
};

// Where the pair loop writes its block sums (StepDissipation's arrays).
struct PairLoopSums {
  double *viscous, *friction, *rolling, *stress;
};

// Sphere-sphere slots: overlap, normal force k_n u_n - c_n v_n (unclipped),
// tangential force rotated with the contact plane, incremented by -k_t v_t dt
// and capped at mu |F_n|; open slots get zero force and drop their state.
// The energy the slots dissipate goes into `dissipation`'s pair blocks
// (energy_ledger.hpp), fitted to the slots before the call.
void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                         StepDissipation& dissipation, PairLoads loads = PairLoads::by_size,
                         const PeriodicImages& images = {});

// The same over slots [slots.begin, slots.end) alone, whatever the thread,
// slots.begin a multiple of StepDissipation::kBlock (the block sums' index):
// for a caller that cuts its share into pieces (fused_step.hpp).
void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                         StepDissipation& dissipation, PairLoads loads,
                         const PeriodicImages& images, ItemRange slots);

// Sphere-wall slots, the same law against a moving plane.
void compute_wall_forces(WallContacts& wc, const Particles& p, const Cell& cell,
                         double friction, double dt, StepDissipation& dissipation);

// The same outside a parallel region, the dissipation discarded (tests).
void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                         const PeriodicImages& images = {});
void compute_wall_forces(WallContacts& wc, const Particles& p, const Cell& cell,
                         double friction, double dt);

// Each wall's normal force, stiffness and damping sums over its touching
// slots (what the servo reads); serial, after compute_wall_forces. Without
// `stiffness`, the stiffness and damping are left as they were (the
// servo's stiffness_interval).
void sum_wall_forces(const WallContacts& wc, Cell& cell, bool stiffness = true);

}  // namespace vt
