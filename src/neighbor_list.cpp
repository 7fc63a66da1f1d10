#include "vibrotriax/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

#include "vibrotriax/thread_share.hpp"

namespace vt {

namespace {

std::uint64_t pair_key(Index a, Index b) {
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

// Counting sort of the slots by their "b" particle, stable in slot order.
void build_b_index(PairContacts& pc, std::size_t n, AlignedVector<Index>& cursor) {
  pc.b_begin.assign(n + 1, 0);
  for (std::size_t c = 0; c < pc.size(); ++c) ++pc.b_begin[pc.b[c] + 1];
  for (std::size_t i = 0; i < n; ++i) pc.b_begin[i + 1] += pc.b_begin[i];
  pc.b_slot.resize(pc.size());
  cursor.assign(pc.b_begin.begin(), pc.b_begin.end() - 1);
  for (std::size_t c = 0; c < pc.size(); ++c) pc.b_slot[cursor[pc.b[c]]++] = static_cast<Index>(c);
}

}  // namespace

double NeighborList::max_displacement(const Particles& p) const {
  if (last_.builds == 0 || last_.x.size() != p.size()) return INFINITY;
  double max_sq = 0.0;
  bool finite = true;
  const ItemRange mine = thread_share(p.size());
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const double *__restrict x0 = last_.x.data(), *__restrict y0 = last_.y.data(),
               *__restrict z0 = last_.z.data();
#pragma omp simd reduction(max : max_sq) reduction(&& : finite)
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    const double dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    const double d2 = dx * dx + dy * dy + dz * dz;
    // std::max would drop a NaN; keep it visible separately.
    finite = finite && std::isfinite(d2);
    max_sq = std::max(max_sq, d2);
  }
  return finite ? std::sqrt(max_sq) : NAN;
}

bool NeighborList::needs_rebuild(double max_particle, const Cell& cell) const {
  if (!(max_particle <= skin_)) return true;  // also infinite (never built) and NaN
  double max_wall = 0.0;
  for (int w = 0; w < 6; ++w)
    max_wall = std::max(max_wall, std::abs(cell.walls[w].position - last_.walls[w]));
  return 2.0 * max_particle > skin_ || max_particle + max_wall > skin_;
}

void NeighborList::bin(const Particles& p) {
  const std::size_t n = p.size();
  double r_max = 0.0;
  std::array<double, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  for (std::size_t i = 0; i < n; ++i) {
    r_max = std::max(r_max, p.radius[i]);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], pos[k][i]);
      hi[k] = std::max(hi[k], pos[k][i]);
    }
  }
  if (n == 0) lo = hi = {0.0, 0.0, 0.0};
  cells_.build(p, lo, hi, 2.0 * r_max + skin_);
}

void NeighborList::reorder(Particles& p, PairContacts& pairs, WallContacts& walls) {
  // Cell order: the cell list's scatter already lists the particles cell by
  // cell. New particle k is old particle cells_.sorted[k].
  bin(p);
  const std::size_t n = p.size();
  new_index_.resize(n);
  for (std::size_t k = 0; k < n; ++k) new_index_[cells_.sorted[k]] = static_cast<Index>(k);
  p.permute(cells_.sorted, scratch_);

  // Renumber the old slots, keeping a < b: when a pair's ends swap, the
  // stored force on "b" becomes the force on the other sphere, so it flips.
  // Then sort them by the new keys, so the merge below works unchanged.
  // Puts an array of slots into the order of keyed_ (sorted new keys).
  // Through the double scratch: every index and wall number is exact in a
  // double, and one buffer serves all arrays without allocating.
  auto apply = [&](auto& array) {
    const std::size_t count = keyed_.size();
    scratch_.resize(count);
    for (std::size_t c = 0; c < count; ++c)
      scratch_[c] = static_cast<double>(array[keyed_[c].second]);
    for (std::size_t c = 0; c < count; ++c)
      array[c] = static_cast<std::decay_t<decltype(array[0])>>(scratch_[c]);
  };

  const std::size_t m = pairs.size();
  keyed_.resize(m);
  for (std::size_t c = 0; c < m; ++c) {
    Index a = new_index_[pairs.a[c]], b = new_index_[pairs.b[c]];
    if (a > b) {
      std::swap(a, b);
      pairs.ftx[c] = -pairs.ftx[c];
      pairs.fty[c] = -pairs.fty[c];
      pairs.ftz[c] = -pairs.ftz[c];
    }
    pairs.a[c] = a;
    pairs.b[c] = b;
    keyed_[c] = {pair_key(a, b), static_cast<Index>(c)};
  }
  std::sort(keyed_.begin(), keyed_.end());
  for (auto* v : {&pairs.ftx, &pairs.fty, &pairs.ftz}) apply(*v);
  for (auto* v : {&pairs.a, &pairs.b}) apply(*v);

  const std::size_t k = walls.size();
  keyed_.resize(k);
  for (std::size_t c = 0; c < k; ++c) {
    walls.particle[c] = new_index_[walls.particle[c]];
    keyed_[c] = {pair_key(walls.particle[c], walls.wall[c]), static_cast<Index>(c)};
  }
  std::sort(keyed_.begin(), keyed_.end());
  for (auto* v : {&walls.ftx, &walls.fty, &walls.ftz}) apply(*v);
  apply(walls.particle);
  apply(walls.wall);
}

void NeighborList::rebuild(Particles& p, const Cell& cell, const Material& material,
                           PairContacts& pairs, WallContacts& walls) {
  // Work-shared like the step: the pair search runs on every thread, the
  // rest (sorting, merging, the wall list) on one; `single` ends with a
  // barrier, so each part sees the previous one complete.
#pragma omp single
  if (reorder_every_ > 0 && last_.builds % reorder_every_ == 0) reorder(p, pairs, walls);
  build_pairs(p, material, next_pairs_);
#pragma omp single
  {
    build_walls(p, cell, material, next_walls_);
    merge_tangential_forces(pairs, walls);
    std::swap(pairs, next_pairs_);
    std::swap(walls, next_walls_);
    last_.x.assign(p.x.begin(), p.x.end());
    last_.y.assign(p.y.begin(), p.y.end());
    last_.z.assign(p.z.begin(), p.z.end());
    for (int w = 0; w < 6; ++w) last_.walls[w] = cell.walls[w].position;
    ++last_.builds;
  }
}

void NeighborList::merge_tangential_forces(const PairContacts& pairs, const WallContacts& walls) {
  // Carry the tangential force of every slot present in both sorted lists.
  std::size_t old = 0;
  for (std::size_t c = 0; c < next_pairs_.size(); ++c) {
    const std::uint64_t key = pair_key(next_pairs_.a[c], next_pairs_.b[c]);
    while (old < pairs.size() && pair_key(pairs.a[old], pairs.b[old]) < key) ++old;
    if (old < pairs.size() && pair_key(pairs.a[old], pairs.b[old]) == key) {
      next_pairs_.ftx[c] = pairs.ftx[old];
      next_pairs_.fty[c] = pairs.fty[old];
      next_pairs_.ftz[c] = pairs.ftz[old];
    }
  }
  old = 0;
  for (std::size_t c = 0; c < next_walls_.size(); ++c) {
    const auto key = std::pair(next_walls_.particle[c], next_walls_.wall[c]);
    while (old < walls.size() && std::pair(walls.particle[old], walls.wall[old]) < key) ++old;
    if (old < walls.size() && std::pair(walls.particle[old], walls.wall[old]) == key) {
      next_walls_.ftx[c] = walls.ftx[old];
      next_walls_.fty[c] = walls.fty[old];
      next_walls_.ftz[c] = walls.ftz[old];
    }
  }
}

void NeighborList::build_pairs(const Particles& p, const Material& material, PairContacts& out) {
  const std::size_t n = p.size();
#pragma omp single
  {
    bin(p);
    count_.resize(n + 1);
  }

  // Two passes over the same search, count then fill, so both run in
  // parallel and write disjoint ranges: the list is the same for any
  // thread count.
  auto visit = [&](std::size_t i, auto&& on_pair) {
    const auto c = cells_.cell_coords(cells_.cell_of[i]);
    for (int dz = -1; dz <= 1; ++dz) {
      const int cz = c[2] + dz;
      if (cz < 0 || cz >= cells_.dims[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int cy = c[1] + dy;
        if (cy < 0 || cy >= cells_.dims[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int cx = c[0] + dx;
          if (cx < 0 || cx >= cells_.dims[0]) continue;
          const int cell = cells_.cell_index(cx, cy, cz);
          for (Index s = cells_.cell_begin[cell]; s < cells_.cell_begin[cell + 1]; ++s) {
            const Index j = cells_.sorted[s];
            if (static_cast<std::size_t>(j) <= i) continue;
            const double ex = p.x[j] - p.x[i], ey = p.y[j] - p.y[i], ez = p.z[j] - p.z[i];
            const double cutoff = p.radius[i] + p.radius[j] + skin_;
            if (ex * ex + ey * ey + ez * ez < cutoff * cutoff) on_pair(j);
          }
        }
      }
    }
  };

  // 16 particles per unit: threads never write the same cache line of count_.
  const ItemRange mine = thread_share(n, 16);
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    Index k = 0;
    visit(i, [&](Index) { ++k; });
    count_[i] = k;
  }
#pragma omp barrier
#pragma omp single
  {
    out.a_begin.resize(n + 1);
    out.a_begin[0] = 0;
    for (std::size_t i = 0; i < n; ++i) out.a_begin[i + 1] = out.a_begin[i] + count_[i];
    out.resize(static_cast<std::size_t>(out.a_begin[n]));
  }
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    Index slot = out.a_begin[i];
    visit(i, [&](Index j) { out.b[slot++] = j; });
    std::sort(out.b.begin() + out.a_begin[i], out.b.begin() + out.a_begin[i + 1]);
    for (Index s = out.a_begin[i]; s < out.a_begin[i + 1]; ++s) {
      const Index j = out.b[s];
      out.a[s] = static_cast<Index>(i);
      const ContactConstants k =
          pair_constants(p.radius[i], p.radius[j], p.mass[i], p.mass[j], material);
      out.kn[s] = k.normal_stiffness;
      out.kt[s] = k.tangential_stiffness;
      out.cn[s] = k.normal_damping;
      out.ftx[s] = out.fty[s] = out.ftz[s] = 0.0;
    }
  }
#pragma omp barrier
#pragma omp single
  build_b_index(out, n, count_);
}

void NeighborList::build_walls(const Particles& p, const Cell& cell, const Material& material,
                               WallContacts& out) {
  const std::size_t n = p.size();
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  auto gap = [&](std::size_t i, int w) {
    const int k = Cell::axis_of(w);
    const double distance = Cell::is_high(w) ? cell.walls[w].position - pos[k][i]
                                             : pos[k][i] - cell.walls[w].position;
    return distance - p.radius[i];
  };
  out.particle_begin.resize(n + 1);
  out.particle_begin[0] = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Index k = 0;
    for (int w = 0; w < 6; ++w) k += gap(i, w) < skin_;
    out.particle_begin[i + 1] = out.particle_begin[i] + k;
  }
  out.resize(static_cast<std::size_t>(out.particle_begin[n]));
  for (std::size_t i = 0; i < n; ++i) {
    Index s = out.particle_begin[i];
    for (int w = 0; w < 6; ++w) {
      if (!(gap(i, w) < skin_)) continue;
      const ContactConstants k = wall_constants(p.radius[i], p.mass[i], material);
      out.particle[s] = static_cast<Index>(i);
      out.wall[s] = static_cast<std::int8_t>(w);
      out.kn[s] = k.normal_stiffness;
      out.kt[s] = k.tangential_stiffness;
      out.cn[s] = k.normal_damping;
      out.ftx[s] = out.fty[s] = out.ftz[s] = 0.0;
      ++s;
    }
  }
}

std::vector<std::pair<Index, Index>> brute_force_pairs(const Particles& p, double cutoff_extra) {
  std::vector<std::pair<Index, Index>> result;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = (p.position(j) - p.position(i)).norm();
      if (d < p.radius[i] + p.radius[j] + cutoff_extra)
        result.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
    }
  return result;
}

}  // namespace vt
