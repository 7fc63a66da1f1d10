#include "setup/grain_sizes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

namespace vt {

namespace {

// Two comma-separated numbers, nothing else on the line.
bool parse_pair(const std::string& line, double& a, double& b) {
  std::istringstream fields(line);
  std::string field;
  std::vector<double> values;
  while (std::getline(fields, field, ',')) {
    char* end = nullptr;
    const double value = std::strtod(field.c_str(), &end);
    const auto parsed = static_cast<std::size_t>(end - field.c_str());
    if (parsed == 0 || field.find_first_not_of(" \t\r", parsed) != std::string::npos) return false;
    values.push_back(value);
  }
  if (values.size() != 2) return false;
  a = values[0];
  b = values[1];
  return true;
}

// The number weight of the curve's segment [k, k+1]: its mass density
// dP/dd over d^3, integrated; the first point's own mass (a step at its
// diameter) is segment -1.
double segment_weight(const Gradation& g, std::size_t k) {
  const double d0 = g.diameter[k], d1 = g.diameter[k + 1];
  const double mass = g.passing[k + 1] - g.passing[k];
  if (mass <= 0.0) return 0.0;
  return mass / (d1 - d0) * 0.5 * (1.0 / (d0 * d0) - 1.0 / (d1 * d1));
}

double step_weight(const Gradation& g) {
  return g.passing[0] / (g.diameter[0] * g.diameter[0] * g.diameter[0]);
}

}  // namespace

Gradation read_gradation_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the gradation file", path));
  Gradation g;
  std::string line;
  int number = 0, last = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    double d = 0.0, passing = 0.0;
    if (!parse_pair(line, d, passing)) {
      if (g.diameter.empty() && last == 0) {
        last = number;  // a header row such as "diameter_m,percent_passing"
        continue;
      }
      throw std::runtime_error(fmt::format(
          "{}:{}: expected two numbers, diameter [m] and percent passing, got '{}'", path,
          number, line));
    }
    last = number;
    if (!std::isfinite(d) || !(d > 0.0))
      throw std::runtime_error(fmt::format("{}:{}: diameter {} must be positive", path, number, d));
    if (!std::isfinite(passing) || passing < 0.0 || passing > 100.0)
      throw std::runtime_error(
          fmt::format("{}:{}: percent passing {} must be in [0, 100]", path, number, passing));
    if (!g.diameter.empty() && (d <= g.diameter.back() || passing < g.passing.back()))
      throw std::runtime_error(fmt::format(
          "{}:{}: the curve is not monotonic: diameter {} m, {} % passing after {} m, {} %: "
          "diameters must increase and the percent passing must not decrease",
          path, number, d, passing, g.diameter.back(), g.passing.back()));
    g.diameter.push_back(d);
    g.passing.push_back(passing);
  }
  if (g.diameter.empty()) throw std::runtime_error(fmt::format("{}: no points in the file", path));
  if (g.passing.back() != 100.0)
    throw std::runtime_error(fmt::format(
        "{}:{}: the curve ends at {} % passing: it must reach 100 % (all the mass)", path, last,
        g.passing.back()));
  return g;
}

Gradation gradation_of(const Config::Particles& p) {
  if (p.size_distribution == SizeDistribution::uniform)
    return {{2.0 * p.radius_min, 2.0 * p.radius_max}, {0.0, 100.0}};
  if (p.size_distribution == SizeDistribution::gradation) return read_gradation_csv(p.gradation_file);
  return {{2.0 * p.radius}, {100.0}};
}

std::vector<double> draw_radii(const Gradation& curve, std::int64_t count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  // The cumulative number weights of the step and the segments.
  std::vector<double> cumulative{step_weight(curve)};
  for (std::size_t k = 0; k + 1 < curve.diameter.size(); ++k)
    cumulative.push_back(cumulative.back() + segment_weight(curve, k));
  std::vector<double> radii;
  radii.reserve(static_cast<std::size_t>(count));
  for (std::int64_t n = 0; n < count; ++n) {
    const double pick = uniform() * cumulative.back();
    const auto segment = static_cast<std::size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    if (segment == 0 || segment >= cumulative.size()) {
      radii.push_back(0.5 * curve.diameter[segment == 0 ? 0 : curve.diameter.size() - 1]);
      continue;
    }
    // Inverse of the d^-3 number density over the segment.
    const double d0 = curve.diameter[segment - 1], d1 = curve.diameter[segment];
    const double a = 1.0 / (d0 * d0), b = 1.0 / (d1 * d1);
    radii.push_back(0.5 / std::sqrt(a - uniform() * (a - b)));
  }
  return radii;
}

double mean_diameter_cubed(const Gradation& curve) {
  // Over a segment the number density goes as d^-3, so the mean of d^3 is
  // the segment's length over its d^-3 integral.
  double weight = step_weight(curve), moment = weight * std::pow(curve.diameter[0], 3);
  for (std::size_t k = 0; k + 1 < curve.diameter.size(); ++k) {
    const double w = segment_weight(curve, k);
    if (w <= 0.0) continue;
    const double d0 = curve.diameter[k], d1 = curve.diameter[k + 1];
    weight += w;
    moment += w * (d1 - d0) / (0.5 * (1.0 / (d0 * d0) - 1.0 / (d1 * d1)));
  }
  return moment / weight;
}

double passing_diameter(const Gradation& curve, double percent) {
  if (percent <= curve.passing.front()) return curve.diameter.front();
  for (std::size_t k = 0; k + 1 < curve.diameter.size(); ++k)
    if (percent <= curve.passing[k + 1] && curve.passing[k + 1] > curve.passing[k])
      return curve.diameter[k] + (percent - curve.passing[k]) /
                                     (curve.passing[k + 1] - curve.passing[k]) *
                                     (curve.diameter[k + 1] - curve.diameter[k]);
  return curve.diameter.back();
}

Gradation gradation_of_specimen(std::span<const double> radii) {
  std::vector<double> d;
  for (const double r : radii) d.push_back(2.0 * r);
  std::sort(d.begin(), d.end());
  double total = 0.0;
  for (const double x : d) total += x * x * x;
  Gradation g;
  double below = 0.0;
  for (const double x : d) {
    below += x * x * x;
    if (!g.diameter.empty() && g.diameter.back() == x) {
      g.passing.back() = 100.0 * below / total;
      continue;
    }
    g.diameter.push_back(x);
    g.passing.push_back(100.0 * below / total);
  }
  return g;
}

GrainStatistics grain_statistics(std::span<const double> radii) {
  if (radii.empty()) return {};
  const Gradation g = gradation_of_specimen(radii);
  GrainStatistics s{passing_diameter(g, 10.0), passing_diameter(g, 50.0),
                    passing_diameter(g, 60.0), 0.0};
  s.uniformity = s.d60 / s.d10;
  return s;
}

}  // namespace vt
