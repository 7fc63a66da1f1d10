#include "engine/neighbor_list.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include <omp.h>

#include "base/thread_share.hpp"

namespace vt {

namespace {

// Adds the lifetime of a single-thread section to a total, for the serial
// fraction that `bench` and `run --profile` report.
struct SerialTimer {
  explicit SerialTimer(double& total) : total_(total) {}
  ~SerialTimer() {
    total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  SerialTimer(const SerialTimer&) = delete;
  SerialTimer& operator=(const SerialTimer&) = delete;
  double& total_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Counting sort of the slots by their "b" particle, stable in slot order.
void build_b_index(PairContacts& pc, std::size_t n, AlignedVector<Index>& cursor) {
  pc.b_begin.assign(n + 1, 0);
  for (std::size_t c = 0; c < pc.size(); ++c) ++pc.b_begin[as_size(pc.b[c]) + 1];
  for (std::size_t i = 0; i < n; ++i) pc.b_begin[i + 1] += pc.b_begin[i];
  pc.b_slot.resize(pc.size());
  cursor.assign(pc.b_begin.begin(), pc.b_begin.end() - 1);
  for (std::size_t c = 0; c < pc.size(); ++c) pc.b_slot[as_size(cursor[as_size(pc.b[c])]++)] = static_cast<Index>(c);
  // Each particle's slots as "b" are in slot order: its first is its earliest.
  pc.b_reach.assign((n + kReachBlock - 1) / kReachBlock, static_cast<Index>(pc.size()));
  for (std::size_t i = 0; i < n; ++i)
    if (pc.b_begin[i + 1] > pc.b_begin[i]) {
      Index& reach = pc.b_reach[i / kReachBlock];
      reach = std::min(reach, pc.b_slot[as_size(pc.b_begin[i])]);
    }
}

}  // namespace

double NeighborList::max_displacement(const Particles& p) const {
  return displacement_bound<false>(p, {1.0, 1.0, 1.0}, {0.0, 0.0, 0.0});
}

double NeighborList::max_displacement(const Particles& p, const Cell& cell) const {
  if (!cell.periodic) return max_displacement(p);
  // In a periodic cell, the displacement from where the affine field has
  // carried the stored position since the build: the affine part of a
  // pair's approach is bounded separately (needs_rebuild).
  std::array<double, 3> stretch, centre;
  for (int k = 0; k < 3; ++k) {
    const auto axis = static_cast<std::size_t>(k);
    stretch[axis] = cell.length(k) / built_length(k);
    centre[axis] = cell.centre(k);
  }
  return displacement_bound<true>(p, stretch, centre);
}

template <bool Affine>
double NeighborList::displacement_bound(const Particles& p, const std::array<double, 3>& stretch,
                                        const std::array<double, 3>& centre) const {
  if (last_.builds == 0 || last_.x.size() != p.size()) return INFINITY;
  double max_sq = 0.0, not_finite = 0.0;
  const ItemRange mine = thread_share(p.size());
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const float *__restrict x0 = last_.x.data(), *__restrict y0 = last_.y.data(),
              *__restrict z0 = last_.z.data();
  const double sx = stretch[0], sy = stretch[1], sz = stretch[2];
  const double cx = centre[0], cy = centre[1], cz = centre[2];
  // Both reductions in doubles: with a `bool &&` reduction GCC vectorised
  // the loop but ran its scalar version.
#pragma omp simd reduction(max : max_sq) reduction(+ : not_finite)
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    double ex = static_cast<double>(x0[i]), ey = static_cast<double>(y0[i]),
           ez = static_cast<double>(z0[i]);
    if constexpr (Affine) {
      ex = cx + sx * (ex - cx);
      ey = cy + sy * (ey - cy);
      ez = cz + sz * (ez - cz);
    }
    const double dx = x[i] - ex, dy = y[i] - ey, dz = z[i] - ez;
    const double d2 = dx * dx + dy * dy + dz * dz;
    // std::max would drop a NaN; count it separately.
    not_finite += std::isfinite(d2) ? 0.0 : 1.0;
    max_sq = std::max(max_sq, d2);
  }
  return not_finite == 0.0 ? std::sqrt(max_sq) + last_.rounding : NAN;
}

void NeighborList::LastBuild::set_rounding() {
  float largest = 0.0f;
  for (const auto* v : {&x, &y, &z})
    for (const float c : *v) largest = std::max(largest, std::abs(c));
  // Rounding to nearest errs by at most half the spacing at the result, and
  // the spacing grows with the magnitude (a NaN leaves it to the check).
  const double spacing = std::nextafter(largest, INFINITY) - largest;
  rounding = 0.5 * std::sqrt(3.0) * spacing;
}

double NeighborList::built_length(int axis) const {
  return last_.walls[Cell::high_wall(axis)] - last_.walls[Cell::low_wall(axis)];
}

bool NeighborList::needs_rebuild(double max_particle, const Cell& cell) const {
  if (!(max_particle <= skin_)) return true;  // also infinite (never built) and NaN
  if (cell.periodic) {
    // A branch d has changed by its two ends' own displacements and by the
    // stretch's (S - 1) d. A pair left out of the lists was at least the
    // cutoff apart, and must close by the skin to touch: the closest of
    // them, at the cutoff, is the one the stretch brings nearest.
    double strain = 0.0;
    for (int k = 0; k < 3; ++k)
      strain = std::max(strain, std::abs(cell.length(k) / built_length(k) - 1.0));
    return 2.0 * max_particle + strain * (2.0 * max_radius_ + skin_) > skin_;
  }
  double max_wall = 0.0;
  for (std::size_t w = 0; w < 6; ++w)
    max_wall = std::max(max_wall, std::abs(cell.walls[w].position - last_.walls[w]));
  return 2.0 * max_particle > skin_ || max_particle + max_wall > skin_;
}

void NeighborList::bin(const Particles& p, const Cell* periodic) {
  const std::size_t n = p.size();
  double r_max = 0.0;
  std::array<double, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  for (std::size_t i = 0; i < n; ++i) {
    r_max = std::max(r_max, p.radius[i]);
    for (std::size_t k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], pos[k][i]);
      hi[k] = std::max(hi[k], pos[k][i]);
    }
  }
  if (n == 0) lo = hi = {0.0, 0.0, 0.0};
  max_radius_ = r_max;
  // A periodic cell's bins tile its box exactly, so that the bins across a
  // face are the neighbours of those along it.
  if (periodic)
    for (int k = 0; k < 3; ++k) {
      lo[static_cast<std::size_t>(k)] = periodic->low(k);
      hi[static_cast<std::size_t>(k)] = periodic->high(k);
    }
  bins_.build(p, lo, hi, 2.0 * r_max + skin_);
}

void NeighborList::reorder(Particles& p, PairContacts& pairs, WallContacts& walls) {
  // Bin order: the bins' scatter already lists the particles bin by bin.
  // New particle k is old particle bins_.sorted[k].
  bin(p, nullptr);
  const std::size_t n = p.size();
  AlignedVector<Index> new_index(n);
  for (std::size_t k = 0; k < n; ++k) new_index[as_size(bins_.sorted[k])] = static_cast<Index>(k);
  // Scratch for this renumbering only (every reorder_every builds): freed
  // at once rather than kept for the whole run.
  AlignedVector<double> scratch;
  p.permute(bins_.sorted, scratch);

  // Renumber the old slots, keeping a < b: when a pair's ends swap, the
  // stored force on "b" becomes the force on the other sphere, so it flips.
  // The old slots need not be sorted again: the merge looks each one up in
  // the new lists by particle.
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    Index a = new_index[as_size(pairs.a[c])], b = new_index[as_size(pairs.b[c])];
    if (a > b) {
      std::swap(a, b);
      pairs.ftx[c] = -pairs.ftx[c];
      pairs.fty[c] = -pairs.fty[c];
      pairs.ftz[c] = -pairs.ftz[c];
      // ... and b's image of a is a's of b, the other way.
      if (pairs.periodic) {
        pairs.sx[c] = -pairs.sx[c];
        pairs.sy[c] = -pairs.sy[c];
        pairs.sz[c] = -pairs.sz[c];
      }
    }
    pairs.a[c] = a;
    pairs.b[c] = b;
  }
  for (std::size_t c = 0; c < walls.size(); ++c) walls.particle[c] = new_index[as_size(walls.particle[c])];
}

void NeighborList::wrap_into_box(Particles& p, const Cell& cell, PairContacts& pairs) {
  // Every centre back into [low, high) by whole box lengths; a slot keeps
  // its branch x_b + H s - x_a, so its shift takes the two moves.
  const std::size_t n = p.size();
  AlignedVector<std::int8_t> moved[3];
  double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  for (int k = 0; k < 3; ++k) {
    const auto axis = static_cast<std::size_t>(k);
    const double low = cell.low(k), length = cell.length(k);
    moved[axis].assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      // A centre strays at most a skin beyond the box between builds.
      const double images = std::floor((pos[axis][i] - low) / length);
      if (images == 0.0 || !std::isfinite(images)) continue;
      pos[axis][i] -= images * length;
      moved[axis][i] = static_cast<std::int8_t>(std::clamp(images, -100.0, 100.0));
    }
  }
  if (!pairs.periodic) return;
  float* shift[3] = {pairs.sx.data(), pairs.sy.data(), pairs.sz.data()};
  for (std::size_t c = 0; c < pairs.size(); ++c)
    for (std::size_t k = 0; k < 3; ++k)
      shift[k][c] += static_cast<float>(moved[k][as_size(pairs.b[c])] - moved[k][as_size(pairs.a[c])]);
}

void NeighborList::rebuild(Particles& p, const Cell& cell, const Material& material,
                           PairContacts& pairs, WallContacts& walls) {
  // Work-shared like the step: the pair search and the constants run on
  // every thread, the rest (renumbering, prefix sums, merging, the wall
  // list) on one; `single` ends with a barrier, so each part sees the
  // previous one complete. kBarriersPerBuild counts them.
#pragma omp single
  {
    const SerialTimer timer(serial_seconds_);
    if (cell.periodic) wrap_into_box(p, cell, pairs);
    next_pairs_.periodic = cell.periodic;
    if (reorder_every_ > 0 && last_.builds % reorder_every_ == 0) reorder(p, pairs, walls);
    // The new lists' tangential forces are built in the storage of the
    // slots' forces F: those are results of the last step, dead until this
    // step's kernel writes every slot's again. So the rebuild keeps no spare
    // copy of F_t (24 bytes per slot).
    std::swap(next_pairs_.ftx, pairs.fx);
    std::swap(next_pairs_.fty, pairs.fy);
    std::swap(next_pairs_.ftz, pairs.fz);
  }
  build_pairs(p, cell, next_pairs_);
#pragma omp single
  {
    const SerialTimer timer(serial_seconds_);
    pairs.alike = alike_pair_constants(p, material);
    next_walls_.alike = alike_wall_constants(p, material);
    next_pairs_.law = slot_law(material, pair_ratios(material));
    next_walls_.law = slot_law(material, wall_ratios(material));
    if (cell.periodic) {  // no sphere touches a face
      next_walls_.resize(0);
      next_walls_.particle_begin.assign(p.size() + 1, 0);
    } else
      build_walls(p, cell, material, next_walls_);
    merge_carried_state(pairs, walls);
    // Only the lists were built aside (the carried state in dead storage,
    // above); the constants and the per-step results are sized in place, so
    // the spare costs 12 bytes per slot rather than a second set of arrays.
    std::swap(pairs.a, next_pairs_.a);
    std::swap(pairs.b, next_pairs_.b);
    std::swap(pairs.a_begin, next_pairs_.a_begin);
    std::swap(pairs.b_begin, next_pairs_.b_begin);
    std::swap(pairs.b_slot, next_pairs_.b_slot);
    std::swap(pairs.b_reach, next_pairs_.b_reach);
    pairs.periodic = next_pairs_.periodic;
    std::swap(pairs.sx, next_pairs_.sx);
    std::swap(pairs.sy, next_pairs_.sy);
    std::swap(pairs.sz, next_pairs_.sz);
    std::swap(pairs.ftx, next_pairs_.ftx);
    std::swap(pairs.fty, next_pairs_.fty);
    std::swap(pairs.ftz, next_pairs_.ftz);
    std::swap(pairs.dashpot, next_pairs_.dashpot);
    for (auto [mine, next] : carried_law_state(pairs, next_pairs_)) std::swap(*mine, *next);
    // ... and the old F_t storage becomes the forces F of the new slots.
    std::swap(pairs.fx, next_pairs_.ftx);
    std::swap(pairs.fy, next_pairs_.fty);
    std::swap(pairs.fz, next_pairs_.ftz);
    pairs.law = next_pairs_.law;
    pairs.resize(pairs.a.size());
    std::swap(walls, next_walls_);
    // Converted to float: rounded to nearest, as LastBuild::rounding assumes.
    last_.x.assign(p.x.begin(), p.x.end());
    last_.y.assign(p.y.begin(), p.y.end());
    last_.z.assign(p.z.begin(), p.z.end());
    last_.set_rounding();
    for (std::size_t w = 0; w < 6; ++w) last_.walls[w] = cell.walls[w].position;
    ++last_.builds;
  }
  const ItemRange mine = thread_share(pairs.alike ? 0 : pairs.size());
  for (std::size_t s = mine.begin; s < mine.end; ++s) {
    const std::size_t i = as_size(pairs.a[s]), j = as_size(pairs.b[s]);
    const ContactConstants k =
        pair_constants(p.radius[i], p.radius[j], p.mass(i), p.mass(j), material);
    pairs.kn[s] = k.normal_stiffness;
    pairs.cn[s] = k.normal_damping;
  }
#pragma omp barrier
}

void NeighborList::merge_carried_state(const PairContacts& pairs, const WallContacts& walls) {
  // Every old slot that is still a candidate hands on its tangential force
  // (and what its law carries besides). The new slots of a particle are a
  // short sorted range (its CSR row), so a scan finds the partner: no sort
  // of the old slots, no key array.
  PairContacts& next = next_pairs_;
  const auto pair_state = carried_law_state(pairs, next);
  for (auto [old, fresh] : pair_state) fresh->assign(next.a.size(), 0.0);
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    const Index b = pairs.b[c];
    const std::size_t a = as_size(pairs.a[c]);
    for (std::size_t s = as_size(next.a_begin[a]); s < as_size(next.a_begin[a + 1]) && next.b[s] <= b; ++s)
      if (next.b[s] == b && (!next.periodic || (next.sx[s] == pairs.sx[c] &&
                                                next.sy[s] == pairs.sy[c] &&
                                                next.sz[s] == pairs.sz[c]))) {
        next.ftx[s] = pairs.ftx[c];
        next.fty[s] = pairs.fty[c];
        next.ftz[s] = pairs.ftz[c];
        next.dashpot[s] = pairs.dashpot[c];
        for (auto [old, fresh] : pair_state) (*fresh)[s] = (*old)[c];
      }
  }
  WallContacts& next_walls = next_walls_;
  const auto wall_state = carried_law_state(walls, next_walls);
  for (auto [old, fresh] : wall_state) fresh->assign(next_walls.size(), 0.0);
  for (std::size_t c = 0; c < walls.size(); ++c) {
    const std::size_t i = as_size(walls.particle[c]);
    for (std::size_t s = as_size(next_walls.particle_begin[i]);
         s < as_size(next_walls.particle_begin[i + 1]); ++s)
      if (next_walls.wall[s] == walls.wall[c]) {
        next_walls.ftx[s] = walls.ftx[c];
        next_walls.fty[s] = walls.fty[c];
        next_walls.ftz[s] = walls.ftz[c];
        next_walls.dashpot[s] = walls.dashpot[c];
        for (auto [old, fresh] : wall_state) (*fresh)[s] = (*old)[c];
      }
  }
}

void NeighborList::build_pairs(const Particles& p, const Cell& cell, PairContacts& out) {
  const std::size_t n = p.size();
  const bool periodic = cell.periodic;
#pragma omp single
  {
    const SerialTimer timer(serial_seconds_);
    bin(p, periodic ? &cell : nullptr);
    count_.resize(n + 1);
    found_.resize(static_cast<std::size_t>(omp_get_num_threads()));
  }

  // One search: each thread lists the partners of its own (contiguous)
  // particles in its own buffer, sorted per particle; after the prefix sum
  // its slots are one contiguous range, copied in one go. The list is the
  // same for any thread count. In a periodic cell the bins wrap across the
  // faces, and a partner is found as an image: its index and the image's
  // shift s travel as one key j * 32 + code(s) (kPeriodicImages), so the
  // same sort orders the slots by (b, s).
  const std::array<double, 3> box{cell.length(0), cell.length(1), cell.length(2)};
  auto visit = [&](std::size_t i, auto&& on_pair) {
    const auto c = bins_.bin_coords(bins_.bin_of[i]);
    // The neighbouring bin along an axis, and the image shift it lies in.
    const auto neighbour = [&](int axis, int d, int& shift) {
      const int dims = bins_.dims[static_cast<std::size_t>(axis)];
      int bin = c[static_cast<std::size_t>(axis)] + d;
      shift = 0;
      if (periodic && bin < 0) bin += dims, shift = -1;
      if (periodic && bin >= dims) bin -= dims, shift = 1;
      return bin >= 0 && bin < dims ? bin : -1;
    };
    for (int dz = -1; dz <= 1; ++dz) {
      int sz = 0;
      const int cz = neighbour(2, dz, sz);
      if (cz < 0) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        int sy = 0;
        const int cy = neighbour(1, dy, sy);
        if (cy < 0) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          int sx = 0;
          const int cx = neighbour(0, dx, sx);
          if (cx < 0) continue;
          const auto bin = static_cast<std::size_t>(bins_.bin_index(cx, cy, cz));
          const double ox = sx * box[0], oy = sy * box[1], oz = sz * box[2];
          for (std::size_t s = as_size(bins_.bin_begin[bin]);
               s < as_size(bins_.bin_begin[bin + 1]); ++s) {
            const Index j = bins_.sorted[s];
            if (as_size(j) <= i) continue;
            const double *x = p.x.data(), *y = p.y.data(), *z = p.z.data(), *r = p.radius.data();
            const double ex = x[j] - x[i], ey = y[j] - y[i], ez = z[j] - z[i];
            const double cutoff = r[i] + r[j] + skin_;
            if (!periodic) {
              if (ex * ex + ey * ey + ez * ez < cutoff * cutoff) on_pair(j);
              continue;
            }
            const double fx = ex + ox, fy = ey + oy, fz = ez + oz;
            if (fx * fx + fy * fy + fz * fz < cutoff * cutoff)
              on_pair(static_cast<Index>(j * kPeriodicImages + image_code(sx, sy, sz)));
          }
        }
      }
    }
  };

  // 16 particles per unit: threads never write the same cache line of count_.
  const ItemRange mine = thread_share(n, 16);
  AlignedVector<Index>& found = found_[static_cast<std::size_t>(omp_get_thread_num())];
  found.clear();
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    const std::size_t first = found.size();
    visit(i, [&](Index j) { found.push_back(j); });
    std::sort(found.begin() + static_cast<std::ptrdiff_t>(first), found.end());
    count_[i] = static_cast<Index>(found.size() - first);
  }
#pragma omp barrier
#pragma omp single
  {
    const SerialTimer timer(serial_seconds_);
    out.a_begin.resize(n + 1);
    out.a_begin[0] = 0;
    for (std::size_t i = 0; i < n; ++i) out.a_begin[i + 1] = out.a_begin[i] + count_[i];
    const auto m = static_cast<std::size_t>(out.a_begin[n]);
    for (auto* v : {&out.a, &out.b}) v->resize(m);
    for (auto* v : {&out.ftx, &out.fty, &out.ftz}) v->resize(m);
    out.dashpot.resize(m);
    for (auto* v : {&out.sx, &out.sy, &out.sz})
      if (periodic)
        v->resize(m);
      else
        *v = AlignedVector<float>();
  }
  const std::size_t offset = as_size(out.a_begin[mine.begin]);
  if (periodic)
    for (std::size_t k = 0; k < found.size(); ++k) {
      const Index key = found[k];
      const int code = key % kPeriodicImages;
      const int sx = code % 3 - 1, sy = (code / 3) % 3 - 1, sz = code / 9 - 1;  // image_code's inverse
      out.b[offset + k] = key / kPeriodicImages;
      out.sx[offset + k] = static_cast<float>(sx);
      out.sy[offset + k] = static_cast<float>(sy);
      out.sz[offset + k] = static_cast<float>(sz);
    }
  else
    std::copy(found.begin(), found.end(), out.b.begin() + static_cast<std::ptrdiff_t>(offset));
  // Freed, not kept for the next build: 4 bytes per slot for the rest of
  // the run against a few reallocations while the next search grows it.
  found = AlignedVector<Index>();
  for (std::size_t i = mine.begin; i < mine.end; ++i)
    for (std::size_t s = as_size(out.a_begin[i]); s < as_size(out.a_begin[i + 1]); ++s) {
      out.a[s] = static_cast<Index>(i);
      out.ftx[s] = out.fty[s] = out.ftz[s] = 0.0;
      out.dashpot[s] = 0.0f;
    }
#pragma omp barrier
#pragma omp single
  {
    const SerialTimer timer(serial_seconds_);
    build_b_index(out, n, count_);
    // The search's scratch is freed until the next build (which is at
    // least a few steps away): 20 to 30 bytes per particle for the rest of
    // the run, against a few allocations per build.
    count_ = AlignedVector<Index>();
    bins_ = Bins();
  }
}

void NeighborList::build_walls(const Particles& p, const Cell& cell, const Material& material,
                               WallContacts& out) {
  const std::size_t n = p.size();
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  auto gap = [&](std::size_t i, int w) {
    const int k = Cell::axis_of(w);
    const double distance = Cell::is_high(w) ? cell.wall(w).position - pos[k][i]
                                             : pos[k][i] - cell.wall(w).position;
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
    std::size_t s = as_size(out.particle_begin[i]);
    for (int w = 0; w < 6; ++w) {
      if (!(gap(i, w) < skin_)) continue;
      out.particle[s] = static_cast<Index>(i);
      out.wall[s] = w;
      if (!out.alike) {
        const ContactConstants k = wall_constants(p.radius[i], p.mass(i), material);
        out.kn[s] = k.normal_stiffness;
        out.cn[s] = k.normal_damping;
      }
      out.ftx[s] = out.fty[s] = out.ftz[s] = 0.0;
      out.dashpot[s] = 0.0f;
      ++s;
    }
  }
}

namespace {

// The one radius of all spheres, if they are alike.
std::optional<double> common_radius(const Particles& p) {
  if (p.size() == 0) return std::nullopt;
  const double r = p.radius[0];
  for (const double other : p.radius)
    if (other != r) return std::nullopt;
  return r;
}

}  // namespace

// The very calls the slots would make, with every argument the same.
std::optional<AlikeConstants> alike_pair_constants(const Particles& p, const Material& material) {
  const std::optional<double> r = common_radius(p);
  if (!r) return std::nullopt;
  const ContactConstants k = pair_constants(*r, *r, p.mass(0), p.mass(0), material);
  return AlikeConstants{*r, k.normal_stiffness, k.normal_damping};
}

std::optional<AlikeConstants> alike_wall_constants(const Particles& p, const Material& material) {
  const std::optional<double> r = common_radius(p);
  if (!r) return std::nullopt;
  const ContactConstants k = wall_constants(*r, p.mass(0), material);
  return AlikeConstants{*r, k.normal_stiffness, k.normal_damping};
}

}  // namespace vt
