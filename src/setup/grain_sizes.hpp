// The sizes of a specimen's spheres (docs/model.md section 7): one radius, a uniform range, or a
// soil's gradation (percent passing by mass against diameter, as a sieve
// analysis gives it), drawn by mass: the mass fraction of the spheres below
// a diameter follows the curve. And the statistics of the specimen made.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "config/config.hpp"

namespace vt {

// Percent passing by mass against diameter, both increasing; the last
// point at 100 %. A first point above 0 % puts that much mass at its
// diameter exactly.
struct Gradation {
  std::vector<double> diameter;  // m
  std::vector<double> passing;   // %, 0 to 100
};

// Reads rows of `diameter, percent passing` (a header line and '#' comments
// allowed). Throws std::runtime_error naming the file and the line: a
// diameter that is not positive, a curve that is not monotonic, one that
// does not reach 100 %.
Gradation read_gradation_csv(const std::string& path);

// The curve of a config's spheres: a step at 2 radius for "mono", a
// straight line from 2 radius_min to 2 radius_max for "uniform", the file
// for "gradation". Throws std::runtime_error as read_gradation_csv.
Gradation gradation_of(const Config::Particles& particles);

// `count` radii drawn from the curve by mass, deterministic from `seed`.
std::vector<double> draw_radii(const Gradation& curve, std::int64_t count, std::uint64_t seed);

// The number-weighted mean of d^3 over the curve, m^3: a sphere's expected
// volume is pi/6 times it.
double mean_diameter_cubed(const Gradation& curve);

// D_x: the diameter with x % of the mass passing, on a curve.
double passing_diameter(const Gradation& curve, double percent);

// The curve of a specimen actually made, from its radii.
Gradation gradation_of_specimen(std::span<const double> radii);

struct GrainStatistics {
  double d10 = 0.0, d50 = 0.0, d60 = 0.0;  // m
  double uniformity = 0.0;                 // Cu = D60 / D10
};
GrainStatistics grain_statistics(std::span<const double> radii);

}  // namespace vt
