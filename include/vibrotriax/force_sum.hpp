// Per-particle resultant force and torque, gathered from the contact slots
// through the CSR indices in a fixed order: no atomics, no per-thread copies,
// and the same bits for any thread count.
#pragma once

#include "vibrotriax/contacts.hpp"
#include "vibrotriax/particles.hpp"

namespace vt {

void sum_forces(Particles& p, const PairContacts& pc, const WallContacts& wc);

}  // namespace vt
