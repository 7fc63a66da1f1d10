#include "setup/packing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>

#include "base/limits.hpp"

namespace vt {

std::vector<Sphere> random_cloud(std::int64_t count, double radius, double size,
                                 std::uint64_t seed) {
  if (count < 0 || count > kMaxParticles)
    throw std::runtime_error(fmt::format(
        "cannot place {} spheres: at most {} (particles.count, base/limits.hpp)", count,
        kMaxParticles));
  return random_cloud(std::vector<double>(static_cast<std::size_t>(count), radius), size, seed);
}

namespace {

// The spheres placed so far, hashed by cells at least the largest diameter
// wide: a new sphere only needs to be checked against the 27 cells around
// it. At most 2^20 cells a side, so that the cell numbers and their 64-bit
// keys cannot overflow (larger cells only mean more candidates, never a
// missed overlap).
class PlacedSpheres {
 public:
  PlacedSpheres(double size, double r_max, std::size_t count) {
    const double width = 2.0 * r_max;
    constexpr int kMaxCellsPerSide = 1 << 20;
    const double per_side = std::floor(size / width);
    cells_ = per_side >= kMaxCellsPerSide ? kMaxCellsPerSide
                                          : std::max(1, static_cast<int>(per_side));
    cell_width_ = per_side >= kMaxCellsPerSide ? size / kMaxCellsPerSide : width;
    spheres_.reserve(count);
  }

  // Whether a sphere at `x` of `radius` overlaps none placed.
  bool is_free(const Eigen::Vector3d& x, double radius) const {
    return !first_placed(x, [&](const Sphere& s) {
      const double contact = radius + s.radius;
      return (s.position - x).squaredNorm() < contact * contact;
    });
  }

  // The first placed sphere that a sphere at `x` of `radius` overlaps by
  // more than `fraction` of the smaller radius.
  std::optional<std::size_t> overlapped_beyond(const Eigen::Vector3d& x, double radius,
                                               double fraction) const {
    return first_placed(x, [&](const Sphere& s) {
      return radius + s.radius - (s.position - x).norm() > fraction * std::min(radius, s.radius);
    });
  }

  void place(const Eigen::Vector3d& x, double radius) {
    grid_[key(cell_of(x))].push_back(spheres_.size());
    spheres_.push_back({x, radius});
  }

  std::size_t size() const { return spheres_.size(); }
  std::vector<Sphere> take() { return std::move(spheres_); }

 private:
  // The first placed sphere near `x` (in the 27 cells around it) for which
  // `hit` holds.
  template <class Hit>
  std::optional<std::size_t> first_placed(const Eigen::Vector3d& x, Hit&& hit) const {
    const Eigen::Vector3i c = cell_of(x);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i n = c + Eigen::Vector3i(dx, dy, dz);
          if ((n.array() < 0).any() || (n.array() >= cells_).any()) continue;
          const auto it = grid_.find(key(n));
          if (it == grid_.end()) continue;
          for (const std::size_t j : it->second)
            if (hit(spheres_[j])) return j;
        }
    return std::nullopt;
  }

  Eigen::Vector3i cell_of(const Eigen::Vector3d& x) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) {
      const double f = std::floor(x[k] / cell_width_);
      c[k] = f <= 0.0 ? 0 : f >= cells_ - 1 ? cells_ - 1 : static_cast<int>(f);
    }
    return c;
  }
  std::int64_t key(const Eigen::Vector3i& c) const {
    return (static_cast<std::int64_t>(c.z()) * cells_ + c.y()) * cells_ + c.x();
  }

  int cells_ = 1;
  double cell_width_ = 0.0;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid_;
  std::vector<Sphere> spheres_;
};

}  // namespace

std::vector<Sphere> random_cloud(const std::vector<double>& radii, double size,
                                 std::uint64_t seed) {
  const auto count = static_cast<std::int64_t>(radii.size());
  if (count > kMaxParticles)
    throw std::runtime_error(fmt::format(
        "cannot place {} spheres: at most {} (particles.count, base/limits.hpp)", count,
        kMaxParticles));
  if (radii.empty()) return {};
  const double r_min = *std::min_element(radii.begin(), radii.end());
  const double r_max = *std::max_element(radii.begin(), radii.end());
  if (!(size >= 2.0 * r_max))
    throw std::runtime_error(fmt::format(
        "a sphere of radius {} m does not fit in a cube of side {} m (cell.size)", r_max, size));
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  PlacedSpheres placed(size, r_max, radii.size());
  // count <= kMaxParticles, so this cannot overflow.
  const std::int64_t max_attempts = 1000 * count + 100000;
  for (std::int64_t attempt = 0; static_cast<std::int64_t>(placed.size()) < count; ++attempt) {
    if (attempt >= max_attempts)
      throw std::runtime_error(fmt::format(
          "could not place {} non-overlapping spheres of radius {} in a cube of side {} m "
          "(placed {}): lower particles.count or raise cell.size",
          count,
          r_min == r_max ? fmt::format("{} m", r_max) : fmt::format("{} to {} m", r_min, r_max),
          size, placed.size()));
    const double radius = radii[placed.size()];
    const Eigen::Vector3d x(radius + (size - 2 * radius) * uniform(),
                            radius + (size - 2 * radius) * uniform(),
                            radius + (size - 2 * radius) * uniform());
    if (placed.is_free(x, radius)) placed.place(x, radius);
  }
  return placed.take();
}

namespace {

// Exactly four comma-separated numbers, nothing else on the line.
bool parse_numbers(const std::string& line, std::vector<double>& out) {
  out.clear();
  std::istringstream fields(line);
  std::string field;
  while (std::getline(fields, field, ',')) {
    char* end = nullptr;
    const double value = std::strtod(field.c_str(), &end);
    const auto parsed = static_cast<std::size_t>(end - field.c_str());
    if (parsed == 0 || field.find_first_not_of(" \t\r", parsed) != std::string::npos)
      return false;
    out.push_back(value);
  }
  return out.size() == 4;
}

// Two spheres whose overlap passes this fraction of the smaller radius are
// refused: rows written twice or misplaced, whose spring would fling them
// apart at the first step (the run blew up with NaN positions). A compacted
// packing overlaps far less: about 0.1 % of a radius at the reference's 40
// kPa (linear law), 2 % with Hertz-Mindlin, some 4 % at 1 MPa.
constexpr double kDeepOverlap = 0.5;

// Every pair of spheres of a packing file, against kDeepOverlap; `rows` are
// the spheres' lines in the file. In a periodic cell of side `size`, also
// each sphere's images across the faces it is near.
void refuse_deep_overlaps(const std::vector<Sphere>& spheres, const std::vector<int>& rows,
                          double size, const std::string& path, bool periodic) {
  double r_max = 0.0;
  for (const Sphere& s : spheres) r_max = std::max(r_max, s.radius);
  PlacedSpheres placed(size, r_max, spheres.size());
  const int reach = periodic ? 1 : 0;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const Sphere& s = spheres[i];
    for (int sz = -reach; sz <= reach; ++sz)
      for (int sy = -reach; sy <= reach; ++sy)
        for (int sx = -reach; sx <= reach; ++sx) {
          const Eigen::Vector3d shift(sx, sy, sz);
          const Eigen::Vector3d image = s.position + size * shift;
          // Only images within a diameter of the box can touch a sphere in it.
          if (((image.array() < -2.0 * r_max) || (image.array() > size + 2.0 * r_max)).any())
            continue;
          const auto j = placed.overlapped_beyond(image, s.radius, kDeepOverlap);
          if (!j) continue;
          const Sphere& o = spheres[*j];
          throw std::runtime_error(fmt::format(
              "{}:{} and {}:{}: the spheres overlap by {:.3g} m{}, more than {} of the smaller "
              "radius ({} m): a row written twice or misplaced?",
              path, rows[*j], path, rows[i], s.radius + o.radius - (image - o.position).norm(),
              shift.isZero() ? "" : " across a periodic face", kDeepOverlap,
              std::min(s.radius, o.radius)));
        }
    placed.place(s.position, s.radius);
  }
}

}  // namespace

std::vector<Sphere> read_packing_csv(const std::string& path, double size, bool periodic) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the packing file", path));
  std::vector<Sphere> spheres;
  std::vector<int> rows;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<double> v;
    if (!parse_numbers(line, v)) {
      if (number == 1) continue;  // a header row such as "x,y,z,r"
      throw std::runtime_error(fmt::format("{}:{}: expected four numbers x,y,z,r, got '{}'",
                                           path, number, line));
    }
    Sphere s{{v[0], v[1], v[2]}, v[3]};
    if (!std::isfinite(s.radius) || !(s.radius > 0.0))
      throw std::runtime_error(fmt::format("{}:{}: radius must be positive, got {}", path,
                                           number, s.radius));
    // A periodic packing (another code's, unwrapped) may place centres in
    // any image of the box: each is wrapped into it.
    if (periodic)
      for (int k = 0; k < 3; ++k)
        if (std::isfinite(s.position[k])) s.position[k] -= size * std::floor(s.position[k] / size);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(s.position[k]) ||
          (!periodic && (s.position[k] - s.radius < 0.0 || s.position[k] + s.radius > size)))
        throw std::runtime_error(fmt::format(
            "{}:{}: sphere ({}, {}, {}) r={} is not inside the cell [0, {}]^3 (cell.size)", path,
            number, s.position[0], s.position[1], s.position[2], s.radius, size));
    spheres.push_back(s);
    rows.push_back(number);
    if (static_cast<std::int64_t>(spheres.size()) > kMaxParticles)
      throw std::runtime_error(fmt::format("{}:{}: more than {} spheres (base/limits.hpp)",
                                           path, number, kMaxParticles));
  }
  if (spheres.empty()) throw std::runtime_error(fmt::format("{}: no spheres in the file", path));
  refuse_deep_overlaps(spheres, rows, size, path, periodic);
  return spheres;
}

}  // namespace vt
