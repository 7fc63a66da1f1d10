// Dense contact arrays in structure-of-arrays form.
//
// Every candidate pair of the neighbour list is a slot here; it is a contact
// while its overlap is positive. Slots are sorted by (a, b) with a < b, which
// makes each particle's "a" contacts a contiguous range, and lets the
// persistent tangential forces be carried across rebuilds by merging two
// sorted lists. The per-particle sum reads the slots through a CSR index in a
// fixed order, so forces are bitwise independent of the thread count.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "base/aligned_vector.hpp"
#include "engine/contact_law.hpp"

namespace vt {

using Index = std::int32_t;

// A storage index as a subscript: indices are never negative, and 32 bits
// halve the memory of the index arrays.
constexpr std::size_t as_size(Index i) { return static_cast<std::size_t>(i); }

// The particle blocks of PairContacts::b_reach: ForceBlock's.
constexpr std::size_t kReachBlock = 256;

// The constants every slot shares when all spheres are alike (one radius,
// hence one mass, as in every specimen the config generates): the slots then
// store none, and the kernels read neither them nor the radii.
struct AlikeConstants {
  double radius = 0.0;                           // m
  double kn = 0.0, cn = 0.0;                     // N/m, N s/m
};

// What the law of every slot of a kind shares, set from the Material at each
// neighbour build (Material: contact_law.hpp).
struct SlotLaw {
  double tangential_ratio = 0.0;          // k_t / k_n (Hertz-Mindlin: T / K)
  double tangential_damping_ratio = 0.0;  // Hertz-Mindlin's c_t / c_n
  bool yade_dashpot = false;              // Material::yade_dashpot
  bool yade_shear = false;                // Material::yade_shear
  bool hertz_mindlin = false;
  bool mindlin_rescale = true;
  double rolling_friction = 0.0, rolling_damping = 0.0;
  bool rolling() const { return rolling_friction > 0.0; }
};

inline SlotLaw slot_law(const Material& m, const SlotRatios& ratios) {
  return {ratios.tangential, ratios.tangential_damping, m.yade_dashpot, m.yade_shear,
          m.hertz_mindlin,    m.mindlin_rescale,        m.rolling_friction, m.rolling_damping};
}

// A Hertz-Mindlin slot's constants times the powers of its overlap u that
// the law takes (a linear slot's as they are): u^(1/2) for the springs'
// "k" (F_n = k u, k_t = ratio k), d(k u)/du = 3/2 k for the normal spring's
// stiffness, u^(1/4) for the dashpot.
inline double contact_stiffness(const SlotLaw& law, double k, double u) {
  return law.hertz_mindlin ? k * std::sqrt(std::max(u, 0.0)) : k;
}
inline double stiffness_now(const SlotLaw& law, double k, double u) {
  return law.hertz_mindlin ? 1.5 * contact_stiffness(law, k, u) : k;
}
inline double damping_now(const SlotLaw& law, double c, double u) {
  return law.hertz_mindlin ? c * std::sqrt(std::sqrt(std::max(u, 0.0))) : c;
}

// What both kinds of slot read of their constants and their law, for the
// observers and tests (the kernels read the arrays directly): a slot's
// constants, per slot or shared (`alike`), and its stiffnesses and damping
// now, at its overlap (the linear law's are constants; Hertz-Mindlin's grow
// with the overlap): the normal spring's dF/du, the tangential spring, c_n.
template <class Slots>
struct SlotConstants {
  double normal_stiffness(std::size_t c) const {
    const Slots& s = slots();
    return s.alike ? s.alike->kn : s.kn[c];
  }
  double normal_damping(std::size_t c) const {
    const Slots& s = slots();
    return s.alike ? s.alike->cn : s.cn[c];
  }
  double normal_stiffness_now(std::size_t c) const {
    return stiffness_now(slots().law, normal_stiffness(c), slots().overlap[c]);
  }
  double tangential_stiffness_now(std::size_t c) const {
    const Slots& s = slots();
    return s.law.tangential_ratio * contact_stiffness(s.law, normal_stiffness(c), s.overlap[c]);
  }
  double normal_damping_now(std::size_t c) const {
    return damping_now(slots().law, normal_damping(c), slots().overlap[c]);
  }

 private:
  const Slots& slots() const { return static_cast<const Slots&>(*this); }
};

struct PairContacts : SlotConstants<PairContacts> {
  AlignedVector<Index> a, b;                     // particle storage indices, a < b
  // In a periodic cell (else empty): the image of b that a touches, as the
  // integer shift s (-1, 0 or 1 per axis, in floats: the loop converts them
  // as it does its other single-precision stream), so that the branch
  // vector is x_b + H s - x_a. A pair may hold two slots of two images in
  // a cell less than twice the cutoff wide; slots are sorted by (a, b, s).
  bool periodic = false;
  AlignedVector<float> sx, sy, sz;
  // Contact constants (Ip2): one per slot, or none when all spheres are alike.
  AlignedVector<double> kn, cn;
  std::optional<AlikeConstants> alike;
  SlotLaw law;
  // The tangential force on b, N, as applied (the persistent state of the
  // linear law; Hertz-Mindlin's spring is it plus the dashpot's part td).
  AlignedVector<double> ftx, fty, ftz;
  // The dashpot's force c_n v_n of the last step, N (0 where open): the
  // energy ledger counts its work a step late, against the velocity centred
  // on that step (energy_ledger.hpp). Single precision: it feeds only the
  // ledger, and 4 bytes per slot less.
  AlignedVector<float> dashpot;
  // Hertz-Mindlin only (else empty): the tangential dashpot's force c_t v_t,
  // so that the spring is F_t + td; carried with F_t.
  AlignedVector<double> tdx, tdy, tdz;
  // Rolling resistance only (else empty): the rolling torque on a as applied
  // (on b: minus), N m, and its viscous part, so that the spring is mr + rd.
  AlignedVector<double> mrx, mry, mrz, rdx, rdy, rdz;
  // Yade's shear geometry only (else empty): the last step's unit normal,
  // about whose change ScGeom turns the stored force. (A wall's normal
  // never turns: wall slots have none.)
  AlignedVector<double> nox, noy, noz;
  // Results of the current step (zero where the pair is not touching).
  AlignedVector<double> overlap;                 // u_n, m (negative: open)
  AlignedVector<double> fx, fy, fz;              // total force on b (on a: minus), N
  // The torque per unit lever arm, -n x F_t, the same for both ends: an end
  // of radius R feels (R - overlap/2) times it.
  AlignedVector<double> mx, my, mz;              // N

  // CSR: particle i's contacts as "a" are [a_begin[i], a_begin[i+1]); as "b"
  // they are b_slot[b_begin[i] .. b_begin[i+1]).
  AlignedVector<Index> a_begin, b_begin, b_slot;
  // Per block of kReachBlock particles, the earliest slot in which one of
  // them is "b" (size() if none): a fused step finishes a block inside the
  // pair loop only if that slot is the same thread's (fused_step.hpp).
  // Derived by the neighbour build; empty in slots read from a checkpoint
  // until the next build (those steps are not fused: the same bits).
  AlignedVector<Index> b_reach;

  std::size_t size() const { return a.size(); }
  // |F_n| = |F - F_t|: not stored, since the step itself never needs it.
  double normal_force_magnitude(std::size_t c) const {
    const double x = fx[c] - ftx[c], y = fy[c] - fty[c], z = fz[c] - ftz[c];
    return std::sqrt(x * x + y * y + z * z);
  }
  // Sizes every per-slot array; the constants only unless `alike`.
  void resize(std::size_t n);
};

// Candidate (particle, wall) slots, sorted by particle then wall.
struct WallContacts : SlotConstants<WallContacts> {
  AlignedVector<Index> particle;
  // Wall number 0..5. Int32, not int8 (as in checkpoints): with int8 lanes
  // GCC vectorises the wall kernel 64 slots at a time and spills.
  AlignedVector<std::int32_t> wall;
  AlignedVector<double> kn, cn;                  // as for pairs: per slot, or `alike`
  std::optional<AlikeConstants> alike;
  SlotLaw law;                                   // as for pairs
  AlignedVector<double> ftx, fty, ftz;           // tangential force on the particle, as for pairs
  AlignedVector<float> dashpot;                  // as for pairs
  AlignedVector<double> tdx, tdy, tdz;           // as for pairs
  // As for pairs, with the torque on the particle.
  AlignedVector<double> mrx, mry, mrz, rdx, rdy, rdz;
  AlignedVector<double> overlap, normal_force;
  AlignedVector<double> fx, fy, fz;              // total force on the particle
  AlignedVector<double> mx, my, mz;              // torque per lever arm, as for pairs
  AlignedVector<Index> particle_begin;           // CSR by particle

  std::size_t size() const { return particle.size(); }
  void resize(std::size_t n);
};

// The per-slot arrays a neighbour rebuild carries from a contact to its
// successor besides F_t and the dashpot's force, as (from, to) pairs: for
// Hertz-Mindlin the tangential dashpot's part and the last overlap (whose
// change decides the Mindlin rescale), for rolling resistance the torques,
// for Yade's shear geometry the last normal.
// The law is `to`'s.
template <class From, class To>
auto carried_law_state(From& from, To& to) {
  using Array = decltype(&from.tdx);
  std::vector<std::pair<Array, AlignedVector<double>*>> arrays;
  if (to.law.hertz_mindlin)
    for (auto [f, t] : {std::pair{&from.tdx, &to.tdx}, std::pair{&from.tdy, &to.tdy},
                        std::pair{&from.tdz, &to.tdz}, std::pair{&from.overlap, &to.overlap}})
      arrays.emplace_back(f, t);
  if (to.law.rolling())
    for (auto [f, t] : {std::pair{&from.mrx, &to.mrx}, std::pair{&from.mry, &to.mry},
                        std::pair{&from.mrz, &to.mrz}, std::pair{&from.rdx, &to.rdx},
                        std::pair{&from.rdy, &to.rdy}, std::pair{&from.rdz, &to.rdz}})
      arrays.emplace_back(f, t);
  if constexpr (requires { to.nox; })
    if (to.law.yade_shear)
      for (auto [f, t] : {std::pair{&from.nox, &to.nox}, std::pair{&from.noy, &to.noy},
                          std::pair{&from.noz, &to.noz}})
        arrays.emplace_back(f, t);
  return arrays;
}

}  // namespace vt
