// Dense contact arrays in structure-of-arrays form.
//
// Every candidate pair of the neighbour list is a slot here; it is a contact
// while its overlap is positive. Slots are sorted by (a, b) with a < b, which
// makes each particle's "a" contacts a contiguous range, and lets the
// persistent tangential forces be carried across rebuilds by merging two
// sorted lists. The per-particle sum reads the slots through a CSR index in a
// fixed order, so forces are bitwise independent of the thread count.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

#include "base/aligned_vector.hpp"

namespace vt {

using Index = std::int32_t;

// A storage index as a subscript: indices are never negative, and 32 bits
// halve the memory of the index arrays.
constexpr std::size_t as_size(Index i) { return static_cast<std::size_t>(i); }

// The constants every slot shares when all spheres are alike (one radius,
// hence one mass, as in every specimen the config generates): the slots then
// store none, and the kernels read neither them nor the radii.
struct AlikeConstants {
  double radius = 0.0;                           // m
  double kn = 0.0, cn = 0.0;                     // N/m, N s/m
};

struct PairContacts {
  AlignedVector<Index> a, b;                     // particle storage indices, a < b
  // Contact constants (Ip2): one per slot, or none when all spheres are alike.
  AlignedVector<double> kn, cn;
  std::optional<AlikeConstants> alike;
  // k_t / k_n, the same for every slot (E_T / E_N of docs/model.md section 2).
  double tangential_ratio = 0.0;
  bool yade_dashpot = false;                     // Material::yade_dashpot
  AlignedVector<double> ftx, fty, ftz;           // persistent tangential force on b, N
  // The dashpot's force c_n v_n of the last step, N (0 where open): the
  // energy ledger counts its work a step late, against the velocity centred
  // on that step (energy_ledger.hpp). Single precision: it feeds only the
  // ledger, and 4 bytes per slot less.
  AlignedVector<float> dashpot;
  // Results of the current step (zero where the pair is not touching).
  AlignedVector<double> overlap;                 // u_n, m (negative: open)
  AlignedVector<double> fx, fy, fz;              // total force on b (on a: minus), N
  // The torque per unit lever arm, -n x F_t, the same for both ends: an end
  // of radius R feels (R - overlap/2) times it.
  AlignedVector<double> mx, my, mz;              // N

  // CSR: particle i's contacts as "a" are [a_begin[i], a_begin[i+1]); as "b"
  // they are b_slot[b_begin[i] .. b_begin[i+1]).
  AlignedVector<Index> a_begin, b_begin, b_slot;

  std::size_t size() const { return a.size(); }
  double normal_stiffness(std::size_t c) const { return alike ? alike->kn : kn[c]; }
  double normal_damping(std::size_t c) const { return alike ? alike->cn : cn[c]; }
  double tangential_stiffness(std::size_t c) const { return tangential_ratio * normal_stiffness(c); }
  // |F_n| = |F - F_t|: not stored, since the step itself never needs it.
  double normal_force_magnitude(std::size_t c) const {
    const double x = fx[c] - ftx[c], y = fy[c] - fty[c], z = fz[c] - ftz[c];
    return std::sqrt(x * x + y * y + z * z);
  }
  // Sizes every per-slot array; the constants only unless `alike`.
  void resize(std::size_t n);
};

// Candidate (particle, wall) slots, sorted by particle then wall.
struct WallContacts {
  AlignedVector<Index> particle;
  // Wall number 0..5. Int32, not int8 (as in checkpoints): with int8 lanes
  // GCC vectorises the wall kernel 64 slots at a time and spills.
  AlignedVector<std::int32_t> wall;
  AlignedVector<double> kn, cn;                  // as for pairs: per slot, or `alike`
  std::optional<AlikeConstants> alike;
  double tangential_ratio = 0.0;                 // k_t / k_n, as for pairs
  bool yade_dashpot = false;                     // as for pairs
  AlignedVector<double> ftx, fty, ftz;           // persistent tangential force on the particle
  AlignedVector<float> dashpot;                  // as for pairs
  AlignedVector<double> overlap, normal_force;
  AlignedVector<double> fx, fy, fz;              // total force on the particle
  AlignedVector<double> mx, my, mz;              // torque per lever arm, as for pairs
  AlignedVector<Index> particle_begin;           // CSR by particle

  std::size_t size() const { return particle.size(); }
  double normal_stiffness(std::size_t c) const { return alike ? alike->kn : kn[c]; }
  double normal_damping(std::size_t c) const { return alike ? alike->cn : cn[c]; }
  double tangential_stiffness(std::size_t c) const { return tangential_ratio * normal_stiffness(c); }
  void resize(std::size_t n);
};

}  // namespace vt
