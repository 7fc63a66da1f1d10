// The periodic cell's neighbour search against its O(N^2) twin over the 27
// images: every pair (a, b, s) whose branch x_b + H s - x_a is below the
// cutoff, after the rebuild wrapped every centre into the box; and the
// carried tangential force follows a contact across a face and through a
// renumbering.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "engine/neighbor_list.hpp"
#include "setup/packing.hpp"

namespace {

using Image = std::tuple<vt::Index, vt::Index, int, int, int>;

// Every pair of distinct particles and image shift within the cutoff.
std::set<Image> brute_force_images(const vt::Particles& p, const vt::Cell& cell, double skin) {
  std::set<Image> result;
  const double lx = cell.length(0), ly = cell.length(1), lz = cell.length(2);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy)
          for (int sz = -1; sz <= 1; ++sz) {
            const vt::Vec3 d = p.position(j) + vt::Vec3(sx * lx, sy * ly, sz * lz) - p.position(i);
            if (d.norm() < p.radius[i] + p.radius[j] + skin)
              result.emplace(static_cast<vt::Index>(i), static_cast<vt::Index>(j), sx, sy, sz);
          }
  return result;
}

std::set<Image> slot_images(const vt::PairContacts& pc) {
  std::set<Image> result;
  for (std::size_t c = 0; c < pc.size(); ++c)
    result.emplace(pc.a[c], pc.b[c], static_cast<int>(pc.sx[c]), static_cast<int>(pc.sy[c]),
                   static_cast<int>(pc.sz[c]));
  return result;
}

struct PeriodicLists {
  vt::Cell cell;
  vt::NeighborList neighbors;
  vt::PairContacts pairs;
  vt::WallContacts walls;
  PeriodicLists(double size, double skin, std::int64_t reorder_every = 0)
      : cell(vt::Cell::cube(size, vt::WallMode::Fixed)), neighbors(skin, reorder_every) {
    cell.periodic = true;
  }
  void rebuild(vt::Particles& p) { neighbors.rebuild(p, cell, vt::Material{}, pairs, walls); }
};

vt::Particles cloud(int n, double size, std::uint64_t seed) {
  const auto spheres = vt::random_cloud(n, 0.01, size, seed);
  vt::Particles p;
  p.resize(spheres.size());
  p.density = 1000.0;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    p.set_sphere(i, spheres[i].position, spheres[i].radius);
    p.id[i] = static_cast<std::int32_t>(i);
  }
  return p;
}

}  // namespace

// Random walks carry centres out of the box; each rebuild must wrap them
// back and list exactly the brute-force images, in cells of 7 bins a side
// down to 2 and 1 (where the same bin is the neighbour across both faces).
TEST(PeriodicImages, TheListEqualsTheBruteForceImagesAtEveryRebuild) {
  for (const double size : {0.15, 0.05, 0.043}) {
    SCOPED_TRACE(size);
    vt::Particles p = cloud(size > 0.1 ? 200 : size > 0.045 ? 5 : 3, size, 5);
    PeriodicLists lists(size, 0.002, 3);
    std::mt19937_64 rng(11);
    std::normal_distribution<double> step(0.0, 0.004);
    std::size_t across = 0;
    for (int build = 0; build < 12; ++build) {
      lists.rebuild(p);
      for (std::size_t i = 0; i < p.size(); ++i)
        for (int k = 0; k < 3; ++k) {
          const double x = p.position(i)[k];
          ASSERT_GE(x, lists.cell.low(k)) << "particle " << i << " was not wrapped";
          ASSERT_LT(x, lists.cell.high(k)) << "particle " << i << " was not wrapped";
        }
      ASSERT_EQ(slot_images(lists.pairs), brute_force_images(p, lists.cell, 0.002));
      for (std::size_t c = 0; c < lists.pairs.size(); ++c)
        across += lists.pairs.sx[c] != 0.0f || lists.pairs.sy[c] != 0.0f || lists.pairs.sz[c] != 0.0f;
      for (std::size_t i = 0; i < p.size(); ++i)
        p.set_position(i, p.position(i) + vt::Vec3(step(rng), step(rng), step(rng)));
    }
    EXPECT_GE(across, 3u) << "no pair across a face: the test proves nothing";
  }
}

// A stored force is carried through the rebuild as long as its pair keeps
// the same image, also when the rebuild moves an end across a face (its
// shift then changes with it) and when a renumbering swaps the ends.
TEST(PeriodicImages, CarriedForcesFollowTheirImageThroughWrapsAndRenumbering) {
  vt::Particles p;
  p.resize(2);
  p.density = 1000.0;
  const double size = 0.1;
  // Touching across the x face: b's image at x - size is a's neighbour.
  p.set_sphere(0, {0.005, 0.05, 0.05}, 0.01);
  p.set_sphere(1, {0.09, 0.05, 0.05}, 0.01);
  p.id[0] = 0;
  p.id[1] = 1;
  PeriodicLists lists(size, 0.002, 1);
  lists.rebuild(p);
  ASSERT_EQ(lists.pairs.size(), 1u);
  const vt::Index a = lists.pairs.a[0];
  EXPECT_EQ(lists.pairs.sx[0], p.x[a] < 0.05 ? -1.0f : 1.0f);
  const double force = p.id[a] == 0 ? 1.5 : -1.5;  // antisymmetric in the ends
  lists.pairs.ftx[0] = force;
  // The sphere near the low face crosses it; the rebuild wraps it to the
  // high side, and the pair is now inside the box.
  const std::size_t low = p.x[0] < 0.05 ? 0 : 1;
  p.x[low] -= 0.006;
  lists.rebuild(p);
  ASSERT_EQ(lists.pairs.size(), 1u);
  EXPECT_GT(p.x[low], 0.09);
  EXPECT_EQ(lists.pairs.sx[0], 0.0f);
  const vt::Index a2 = lists.pairs.a[0];
  EXPECT_EQ(lists.pairs.ftx[0], p.id[a2] == 0 ? 1.5 : -1.5);
}
