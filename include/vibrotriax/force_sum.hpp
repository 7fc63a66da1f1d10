// Per-particle resultant force and torque, gathered from the contact slots
// through the CSR indices in a fixed order: no atomics, no per-thread copies,
// and the same bits for any thread count.
#pragma once

#include "vibrotriax/contacts.hpp"
#include "vibrotriax/particles.hpp"

namespace vt {

// Particles [begin, end); the integrator calls it block by block, so that
// the forces are still in L1 when it reads them.
void sum_forces(Particles& p, const PairContacts& pc, const WallContacts& wc, std::size_t begin,
                std::size_t end);

inline void sum_forces(Particles& p, const PairContacts& pc, const WallContacts& wc) {
  sum_forces(p, pc, wc, 0, p.size());
}

}  // namespace vt
