// The Verlet-skin neighbour list (bins and skin) against its O(N^2) twin: it must never miss a
// touching pair or a touching wall, over many steps of random motion with
// moving walls, and its candidate list must equal the brute-force one at
// every rebuild.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <map>
#include <set>

#include "base/limits.hpp"
#include "brute_force_pairs.hpp"
#include "engine/bins.hpp"
#include "engine/neighbor_list.hpp"
#include "setup/packing.hpp"

namespace {

vt::Particles polydisperse_cloud(int n, double size, std::uint64_t seed) {
  const auto spheres = vt::random_cloud(n, 0.01, size, seed);
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> shrink(0.5, 1.0);
  vt::Particles p;
  p.resize(spheres.size());
  p.density = 1000.0;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    p.set_sphere(i, spheres[i].position, spheres[i].radius * shrink(rng));
    p.id[i] = static_cast<std::int32_t>(i);
  }
  return p;
}

std::set<std::pair<vt::Index, vt::Index>> candidate_set(const vt::PairContacts& pc) {
  std::set<std::pair<vt::Index, vt::Index>> s;
  for (std::size_t c = 0; c < pc.size(); ++c) s.emplace(pc.a[c], pc.b[c]);
  return s;
}

// The candidate lists of `p` in a cube of side `size` with fixed walls:
// built on construction, and again by rebuild().
struct BuiltLists {
  vt::Cell cell;
  vt::NeighborList neighbors;
  vt::PairContacts pairs;
  vt::WallContacts walls;
  BuiltLists(vt::Particles& p, double size, double skin)
      : cell(vt::Cell::cube(size, vt::WallMode::Fixed)), neighbors(skin) {
    rebuild(p);
  }
  void rebuild(vt::Particles& p) { neighbors.rebuild(p, cell, vt::Material{}, pairs, walls); }
};

double wall_gap(const vt::Particles& p, const vt::Cell& cell, std::size_t i, int w) {
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  const int k = vt::Cell::axis_of(w);
  const double d = vt::Cell::is_high(w) ? cell.walls[w].position - pos[k][i]
                                        : pos[k][i] - cell.walls[w].position;
  return d - p.radius[i];
}

}  // namespace

TEST(NeighborList, NeverMissesATouchingPairOrWallUnderRandomMotion) {
  const double size = 0.2;
  vt::Particles p = polydisperse_cloud(300, size, 7);
  vt::Cell cell = vt::Cell::cube(size, vt::WallMode::Fixed);
  const vt::Material material;
  const double skin = 0.002;  // 0.2 of the nominal radius
  vt::NeighborList neighbors(skin);
  vt::PairContacts pairs;
  vt::WallContacts walls;

  std::mt19937_64 rng(11);
  std::normal_distribution<double> kick(0.0, 1.0);
  // Persistent random velocities, so particles drift far over the run and
  // collide (overlaps are allowed: this tests the search, not the physics).
  std::vector<double> vel(3 * p.size());
  for (double& v : vel) v = 4e-5 * kick(rng);

  int rebuilds_checked = 0;
  std::size_t touching_seen = 0, wall_touching_seen = 0;
  for (int step = 0; step < 1500; ++step) {
    if (neighbors.needs_rebuild(p, cell)) {
      neighbors.rebuild(p, cell, material, pairs, walls);
      // At a rebuild the candidate list is exactly the brute-force one, sorted.
      const auto brute = vt_test::brute_force_pairs(p, skin);
      ASSERT_EQ(pairs.size(), brute.size()) << "step " << step;
      for (std::size_t c = 0; c < brute.size(); ++c) {
        ASSERT_EQ(pairs.a[c], brute[c].first);
        ASSERT_EQ(pairs.b[c], brute[c].second);
      }
      ++rebuilds_checked;
    }
    const auto candidates = candidate_set(pairs);
    for (const auto& [i, j] : vt_test::brute_force_pairs(p, 0.0)) {
      ++touching_seen;
      ASSERT_TRUE(candidates.count({i, j})) << "missed touching pair " << i << "," << j
                                            << " at step " << step;
    }
    std::set<std::pair<vt::Index, int>> wall_candidates;
    for (std::size_t c = 0; c < walls.size(); ++c)
      wall_candidates.emplace(walls.particle[c], walls.wall[c]);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int w = 0; w < 6; ++w)
        if (wall_gap(p, cell, i, w) < 0.0) {
          ++wall_touching_seen;
          ASSERT_TRUE(wall_candidates.count({static_cast<vt::Index>(i), w}))
              << "missed wall contact " << i << "/" << w << " at step " << step;
        }

    // Move: drift plus jitter, reflected inside the moving cell; the cell
    // shrinks and breathes so walls sweep into the sample.
    for (std::size_t i = 0; i < p.size(); ++i) {
      double* pos[3] = {&p.x[i], &p.y[i], &p.z[i]};
      for (int k = 0; k < 3; ++k) {
        *pos[k] += vel[3 * i + k] * 20.0 + 2e-5 * kick(rng);
        *pos[k] = std::clamp(*pos[k], cell.low(k) - 0.5 * p.radius[i],
                             cell.high(k) + 0.5 * p.radius[i]);
      }
    }
    for (int w = 0; w < 6; ++w)
      cell.walls[w].position += (vt::Cell::is_high(w) ? -1.0 : 1.0) * 4e-6 *
                                (1.0 + std::sin(0.01 * step + w));
  }
  EXPECT_GT(rebuilds_checked, 20);
  EXPECT_GT(touching_seen, 1000u);
  EXPECT_GT(wall_touching_seen, 100u);
}

TEST(NeighborList, CarriesTangentialForceAcrossRebuildAndIndexesEverySlotOnce) {
  vt::Particles p = polydisperse_cloud(150, 0.15, 3);
  BuiltLists built(p, 0.15, 0.01);
  vt::PairContacts& pairs = built.pairs;
  vt::WallContacts& walls = built.walls;
  ASSERT_GT(pairs.size(), 30u);
  for (std::size_t c = 0; c < pairs.size(); ++c) pairs.ftx[c] = 1.0 + pairs.a[c] + 1e-3 * pairs.b[c];
  for (std::size_t c = 0; c < walls.size(); ++c) walls.fty[c] = 2.0 + walls.particle[c];

  // The rebuild builds the new tangential forces in the storage of the
  // per-step forces F (dead until the next kernel): fill F with a sentinel
  // that must not leak into any new slot.
  for (auto* f : {&pairs.fx, &pairs.fy, &pairs.fz}) std::fill(f->begin(), f->end(), 7.0);

  // Move one particle far away: its slots disappear, all others survive.
  p.x[0] += 0.05;
  built.rebuild(p);
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    const double carried = 1.0 + pairs.a[c] + 1e-3 * pairs.b[c];
    if (pairs.a[c] == 0) {
      // A new neighbour of the moved particle starts at zero.
      EXPECT_TRUE(pairs.ftx[c] == 0.0 || pairs.ftx[c] == carried) << pairs.ftx[c];
    } else {
      EXPECT_EQ(pairs.ftx[c], carried);
    }
    EXPECT_EQ(pairs.fty[c], 0.0);
    EXPECT_EQ(pairs.ftz[c], 0.0);
  }
  for (std::size_t c = 0; c < walls.size(); ++c)
    if (walls.particle[c] != 0) {
      EXPECT_EQ(walls.fty[c], 2.0 + walls.particle[c]);
    }

  // CSR: each slot is reachable exactly once as "a" and once as "b".
  std::vector<int> as_a(pairs.size(), 0), as_b(pairs.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (vt::Index c = pairs.a_begin[i]; c < pairs.a_begin[i + 1]; ++c) {
      EXPECT_EQ(pairs.a[c], static_cast<vt::Index>(i));
      ++as_a[c];
    }
    for (vt::Index s = pairs.b_begin[i]; s < pairs.b_begin[i + 1]; ++s) {
      EXPECT_EQ(pairs.b[pairs.b_slot[s]], static_cast<vt::Index>(i));
      ++as_b[pairs.b_slot[s]];
    }
  }
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    EXPECT_EQ(as_a[c], 1);
    EXPECT_EQ(as_b[c], 1);
  }
}

TEST(NeighborList, ReorderingRenumbersInCellOrderAndKeepsEveryContactState) {
  vt::Particles p = polydisperse_cloud(150, 0.15, 5);
  // Shuffle the storage order, so that cell order is a real permutation.
  vt::AlignedVector<vt::Index> shuffle(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) shuffle[k] = static_cast<vt::Index>(k);
  std::shuffle(shuffle.begin(), shuffle.end(), std::mt19937_64(9));
  vt::AlignedVector<double> scratch;
  p.permute(shuffle, scratch);
  std::map<std::int64_t, vt::Vec3> position_of;
  for (std::size_t i = 0; i < p.size(); ++i) position_of[p.id[i]] = p.position(i);

  BuiltLists built(p, 0.15, 0.01);  // never renumbered, until restore() below
  vt::PairContacts& pairs = built.pairs;
  vt::WallContacts& walls = built.walls;
  ASSERT_GT(pairs.size(), 30u);
  // A stored force that is antisymmetric in the pair's ids, as the force on
  // "b" is: if renumbering swaps the ends, it must flip sign.
  auto expected = [&](vt::Index a, vt::Index b) { return static_cast<double>(p.id[b] - p.id[a]); };
  for (std::size_t c = 0; c < pairs.size(); ++c) pairs.ftx[c] = expected(pairs.a[c], pairs.b[c]);
  for (std::size_t c = 0; c < walls.size(); ++c) walls.fty[c] = 2.0 + p.id[walls.particle[c]];
  const std::vector<std::int32_t> ids_before(p.id.begin(), p.id.end());
  const std::size_t slots = pairs.size();

  built.neighbors.restore(0.01, 1, built.neighbors.last_build(), largest_radius(p));  // reorder at the next build
  built.rebuild(p);

  EXPECT_NE(std::vector<std::int32_t>(p.id.begin(), p.id.end()), ids_before);
  for (std::size_t i = 0; i < p.size(); ++i)
    EXPECT_EQ(p.position(i), position_of.at(p.id[i])) << "particle id " << p.id[i];
  ASSERT_EQ(pairs.size(), slots);
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    ASSERT_LT(pairs.a[c], pairs.b[c]);
    EXPECT_EQ(pairs.ftx[c], expected(pairs.a[c], pairs.b[c]));
  }
  for (std::size_t c = 0; c < walls.size(); ++c)
    EXPECT_EQ(walls.fty[c], 2.0 + p.id[walls.particle[c]]);
  // Cell order: consecutive particles are mostly spatial neighbours now.
  double jump_before = 0.0, jump_after = 0.0;
  for (std::size_t k = 1; k < p.size(); ++k) {
    jump_after += (p.position(k) - p.position(k - 1)).norm();
    jump_before += (position_of.at(ids_before[k]) - position_of.at(ids_before[k - 1])).norm();
  }
  EXPECT_LT(jump_after, 0.5 * jump_before);
}

// The bin count is computed in 64 bits and refused past the limit: a
// metre-wide box in bins of 10 um (9.4e13 bins of the tiny-radius config)
// overflowed int; a blown-up coordinate must not get through either.
TEST(Bins, RefusesBoxesWithTooManyBinsInsteadOfOverflowing) {
  vt::Particles p;
  p.resize(2);
  p.density = 1000.0;
  p.set_sphere(0, {0.0, 0.0, 0.0}, 1e-6);
  p.set_sphere(1, {1.0, 1.0, 1.0}, 1e-6);
  vt::Bins bins;
  try {
    bins.build(p, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}, 1e-5);
    ADD_FAILURE() << "1e15 bins were accepted";
  } catch (const std::length_error& e) {
    EXPECT_NE(std::string(e.what()).find("bins"), std::string::npos) << e.what();
  }
  EXPECT_THROW(bins.build(p, {0.0, 0.0, 0.0}, {1e300, 1.0, 1.0}, 0.01), std::length_error);
  // 100^3 bins is an ordinary build; 1100^3 is past the limit of 2^30.
  bins.build(p, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}, 0.01);
  EXPECT_EQ(bins.dims, (std::array<int, 3>{100, 100, 100}));
  EXPECT_EQ(bins.bin_begin.size(), 1000001u);
  EXPECT_EQ(bins.bin_begin.back(), 2);
  EXPECT_EQ(bins.bin_of[1], bins.bin_index(99, 99, 99));
  EXPECT_THROW(bins.build(p, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}, 1.0 / 1100), std::length_error);
}

// Slots share their contact constants exactly when every sphere has one
// radius; one odd sphere is enough for per-slot constants, which must then be
// each pair's own (Ip2 of docs/model.md section 2).
TEST(NeighborList, SlotsShareTheirConstantsOnlyWhenEverySphereIsAlike) {
  const vt::Material material;
  const auto spheres = vt::random_cloud(300, 0.01, 0.16, 7);
  vt::Particles alike;
  alike.resize(spheres.size());
  alike.density = 1000.0;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    alike.set_sphere(i, spheres[i].position, 0.01);
    alike.id[i] = static_cast<std::int32_t>(i);
  }
  for (const bool one_odd : {false, true}) {
    vt::Particles p = alike;
    if (one_odd) p.radius[123] = 0.0099;
    const BuiltLists built(p, 0.16, 0.004);
    const vt::PairContacts& pairs = built.pairs;
    const vt::WallContacts& walls = built.walls;
    ASSERT_GT(pairs.size(), 50u);
    ASSERT_GT(walls.size(), 5u);
    EXPECT_EQ(pairs.alike.has_value(), !one_odd);
    EXPECT_EQ(walls.alike.has_value(), !one_odd);
    EXPECT_EQ(pairs.kn.size(), one_odd ? pairs.size() : 0u);
    EXPECT_EQ(walls.cn.size(), one_odd ? walls.size() : 0u);
    for (std::size_t c = 0; c < pairs.size(); ++c) {
      const auto i = static_cast<std::size_t>(pairs.a[c]), j = static_cast<std::size_t>(pairs.b[c]);
      const vt::ContactConstants k =
          vt::pair_constants(p.radius[i], p.radius[j], p.mass(i), p.mass(j), material);
      EXPECT_EQ(pairs.normal_stiffness(c), k.normal_stiffness) << c;
      EXPECT_EQ(pairs.normal_damping(c), k.normal_damping) << c;
    }
    for (std::size_t c = 0; c < walls.size(); ++c) {
      const auto i = static_cast<std::size_t>(walls.particle[c]);
      const vt::ContactConstants k = vt::wall_constants(p.radius[i], p.mass(i), material);
      EXPECT_EQ(walls.normal_stiffness(c), k.normal_stiffness) << c;
      EXPECT_EQ(walls.normal_damping(c), k.normal_damping) << c;
    }
  }
}

// The positions of the last build are kept in single precision; the
// displacement the rebuild decision uses must still bound the true one (from
// the double positions at the build) from above, and exceed it by at most
// twice the stated rounding (once in the distance, once added).
TEST(NeighborList, DisplacementFromSinglePrecisionReferencesNeverUnderestimates) {
  vt::Particles p = polydisperse_cloud(400, 0.3, 11);
  const BuiltLists built(p, 0.3, 0.002);
  const vt::Particles at_build = p;
  const double rounding = built.neighbors.last_build().rounding;
  EXPECT_GT(rounding, 0.0);
  EXPECT_LT(rounding, 3e-8);  // the reference cell of 0.3 m: float spacing 3e-8 m
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> step(-1e-6, 1e-6);
  for (int move = 0; move < 200; ++move) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] += step(rng);
      p.y[i] += step(rng);
      p.z[i] += step(rng);
    }
    double truth = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
      truth = std::max(truth, (p.position(i) - at_build.position(i)).norm());
    const double bound = built.neighbors.max_displacement(p);
    ASSERT_GE(bound, truth) << "after " << move + 1 << " moves";
    ASSERT_LE(bound, truth + 2.0 * rounding + 1e-15) << "after " << move + 1 << " moves";
  }
}
