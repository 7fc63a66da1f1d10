// Per-particle resultant force and torque, gathered from the contact slots
// through the CSR indices in a fixed order: no atomics, no per-thread copies,
// and the same bits for any thread count.
//
// The particles do not store them: the step needs each particle's forces
// only between its sum and its integration, so it sums block by block into
// a buffer on the stack (integrator.cpp). Macroscopic, snapshots, checkpoints
// and blow-up reports sum them again from the slots, which hold the last
// step's results: the same values, and six arrays fewer.
#pragma once

#include <algorithm>
#include <cstddef>

#include "base/aligned_vector.hpp"
#include "engine/contacts.hpp"
#include "engine/particles.hpp"

namespace vt {

// The forces of up to `capacity` consecutive particles: small enough to stay
// in L1 between the sum, which cannot vectorise, and what reads them.
struct ForceBlock {
  static constexpr std::size_t capacity = 256;
  alignas(64) double fx[capacity], fy[capacity], fz[capacity];
  alignas(64) double tx[capacity], ty[capacity], tz[capacity];
};

// Particles [begin, end), at most ForceBlock::capacity of them; particle i's
// force lands at out.fx[i - begin].
void sum_forces(const Particles& p, const PairContacts& pc, const WallContacts& wc,
                std::size_t begin, std::size_t end, ForceBlock& out);

// Sums particles [begin, end) block by block into one buffer on the stack
// and calls visit(first, last, block) for each block [first, last).
template <class Visit>
void for_each_force_block(const Particles& p, const PairContacts& pc, const WallContacts& wc,
                          std::size_t begin, std::size_t end, Visit&& visit) {
  ForceBlock block;
  for (std::size_t first = begin; first < end; first += ForceBlock::capacity) {
    const std::size_t last = std::min(end, first + ForceBlock::capacity);
    sum_forces(p, pc, wc, first, last, block);
    visit(first, last, block);
  }
}

// Every particle's, indexed like the particles.
struct ParticleForces {
  AlignedVector<double> fx, fy, fz, tx, ty, tz;
  std::size_t size() const { return fx.size(); }
  Vec3 force(std::size_t i) const { return {fx[i], fy[i], fz[i]}; }
  Vec3 torque(std::size_t i) const { return {tx[i], ty[i], tz[i]}; }
};
ParticleForces sum_forces(const Particles& p, const PairContacts& pc, const WallContacts& wc);

}  // namespace vt
