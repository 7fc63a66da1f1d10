// Verlet-skin broad phase. Candidate pairs (centre distance below
// R_a + R_b + skin) and candidate wall contacts (gap below skin) are rebuilt
// only once some particle or wall has moved far enough that a contact could
// have formed outside the lists. Rebuilding merges the persistent tangential
// forces of the old slots into the new sorted lists.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "base/limits.hpp"
#include "engine/bins.hpp"
#include "engine/contact_law.hpp"
#include "engine/contacts.hpp"
#include "engine/particles.hpp"
#include "engine/walls.hpp"

namespace vt {

class NeighborList {
 public:
  // What the rebuild decision depends on: part of the run's state.
  struct LastBuild {
    // Particle positions at the last build, in single precision: they only
    // time the rebuilds, and max_displacement adds their rounding error to
    // every displacement, so a rebuild may come a step early but never late.
    AlignedVector<float> x, y, z;
    std::array<double, 6> walls{};             // wall positions at the last build
    std::int64_t builds = 0;
    // A bound on |position - stored position| for every particle: half the
    // float spacing at the largest stored coordinate, times sqrt(3). Derived
    // from x, y, z (set_rounding), below 3e-8 m in a 0.3 m cell.
    double rounding = 0.0;
    void set_rounding();
  };

  // `reorder_every`: every that many builds (and at the first), particles
  // are renumbered in bin order first, so that neighbours in space are
  // neighbours in memory (0: never).
  explicit NeighborList(double skin = 0.0, std::int64_t reorder_every = 0)
      : skin_(skin), reorder_every_(reorder_every) {}

  double skin() const { return skin_; }
  double max_radius() const { return max_radius_; }
  std::int64_t builds() const { return last_.builds; }
  const LastBuild& last_build() const { return last_; }
  // For restoring a checkpoint.
  std::int64_t reorder_every() const { return reorder_every_; }
  // `max_radius`: the particles' largest radius (a periodic cell's rebuild
  // decision reads it).
  void restore(double skin, std::int64_t reorder_every, LastBuild last, double max_radius) {
    skin_ = skin;
    reorder_every_ = reorder_every;
    last_ = std::move(last);
    last_.set_rounding();
    max_radius_ = max_radius;
  }

  // True once a pair or a particle-wall gap may have closed by more than the
  // skin since the last build: 2 max|dx| > skin, or max|dx| + max|dwall| > skin
  // (max|dx| bounded from above: LastBuild::rounding). In a periodic cell,
  // dx is the displacement from the affine field's (max_displacement(p,
  // cell)), and a branch has also stretched with the box: 2 max|dx| + max_k
  // |L_k / L_k,build - 1| (2 r_max + skin) > skin.
  bool needs_rebuild(const Particles& p, const Cell& cell) const {
    return needs_rebuild(max_displacement(p, cell), cell);
  }
  bool needs_rebuild(double max_particle, const Cell& cell) const;
  // An upper bound on the largest particle displacement since the last build,
  // at most twice LastBuild::rounding above it (infinite before the first);
  // NaN if a position is not finite. Work-shared: inside a parallel region,
  // each thread's answer covers its share of the particles.
  double max_displacement(const Particles& p) const;
  // The same in either cell: in a periodic one, from the stored positions
  // carried by the box's stretch since the build about its centre.
  double max_displacement(const Particles& p, const Cell& cell) const;

  // Rebuilds both candidate lists, carrying the tangential forces of slots
  // that survive, and recomputes the contact constants. May renumber the
  // particles (see reorder_every); Particles::id keeps their identity.
  // Called by every thread of a parallel region (or outside one).
  void rebuild(Particles& p, const Cell& cell, const Material& material, PairContacts& pairs,
               WallContacts& walls);
  // The barriers one rebuild adds to a step (its `single` sections and
  // explicit barriers), and the seconds spent so far in its single-thread
  // sections: what limits its scaling.
  static constexpr int kBarriersPerBuild = 8;
  double serial_seconds() const { return serial_seconds_; }

 private:
  template <bool Affine>
  double displacement_bound(const Particles& p, const std::array<double, 3>& stretch,
                            const std::array<double, 3>& centre) const;
  double built_length(int axis) const;
  void reorder(Particles& p, PairContacts& pairs, WallContacts& walls);
  // Periodic: every centre into the box, the old slots' shifts following.
  void wrap_into_box(Particles& p, const Cell& cell, PairContacts& pairs);
  void merge_carried_state(const PairContacts& pairs, const WallContacts& walls);
  // Bins over the particles' extent, or over the faces of a periodic cell.
  void bin(const Particles& p, const Cell* periodic);
  // The sorted candidate lists, their CSR indices and zeroed tangential
  // forces (not the constants or the results); in a periodic cell, their
  // images' shifts.
  void build_pairs(const Particles& p, const Cell& cell, PairContacts& out);
  void build_walls(const Particles& p, const Cell& cell, const Material& material,
                   WallContacts& out);

  double skin_;
  std::int64_t reorder_every_;
  double max_radius_ = 0.0;                  // at the last build (or restore)
  LastBuild last_;
  double serial_seconds_ = 0.0;              // diagnostics only
  Bins bins_;
  AlignedVector<Index> count_;               // per-particle scratch of a build
  std::vector<AlignedVector<Index>> found_;  // per-thread partners found
  PairContacts next_pairs_;                  // lists built here, then swapped in
  WallContacts next_walls_;
  // Scratch for reordering, kept to avoid reallocating.
};

// A periodic search packs a partner's index j and its image's shift s (each
// component -1, 0 or 1) into one key j * kPeriodicImages + image_code(s),
// so a periodic cell holds at most kMaxPeriodicParticles spheres.
constexpr Index kPeriodicImages = 32;
constexpr int image_code(int sx, int sy, int sz) { return (sx + 1) + 3 * (sy + 1) + 9 * (sz + 1); }
static_assert(kMaxPeriodicParticles * kPeriodicImages <= (std::int64_t{1} << 31),
              "a periodic search key must fit an Index");

// The constants every pair slot, and every wall slot, shares when all
// spheres are alike (contacts.hpp); none otherwise.
std::optional<AlikeConstants> alike_pair_constants(const Particles& p, const Material& material);
std::optional<AlikeConstants> alike_wall_constants(const Particles& p, const Material& material);

}  // namespace vt
