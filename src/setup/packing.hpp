// The initial cloud: random non-overlapping spheres in the cubic cell, or a
// packing from another code read from a CSV file of x,y,z,r rows.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace vt {

struct Sphere {
  Eigen::Vector3d position;
  double radius;
};

// Random sequential addition of spheres of the given radii, in their order,
// in [0, size]^3, reproducible from `seed` (own uniform mapping, not the
// library's distributions, so the cloud is the same with any standard
// library). Give the largest first: late large spheres find no room.
// Throws std::runtime_error when the spheres cannot be placed.
std::vector<Sphere> random_cloud(const std::vector<double>& radii, double size,
                                 std::uint64_t seed);

// The same with `count` equal spheres.
std::vector<Sphere> random_cloud(std::int64_t count, double radius, double size,
                                 std::uint64_t seed);

// Reads x,y,z,r rows (a header line and '#' comments are allowed). Errors
// name the file and the line. Every sphere must lie inside [0, size]^3, and
// no two may overlap by more than half the smaller radius (coincident or
// misplaced rows; both lines are named). In a `periodic` cell the centres
// are wrapped into [0, size)^3 instead, and the overlaps are also checked
// across the faces.
std::vector<Sphere> read_packing_csv(const std::string& path, double size, bool periodic = false);

}  // namespace vt
