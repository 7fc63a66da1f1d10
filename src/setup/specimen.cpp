#include "setup/specimen.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "engine/integrator.hpp"
#include "setup/grain_sizes.hpp"
#include "setup/packing.hpp"

namespace vt {

double auto_cell_size(double solid_volume) {
  return std::cbrt(solid_volume / kReferenceCloudFraction);
}

double shear_strain_rate(const Config& c, double radius) {
  return c.shear.inertial_number * std::sqrt(c.compaction.pressure / c.particles.density) /
         (2.0 * radius);
}

double inertial_radius(const Config& c, const Particles& particles) {
  if (c.particles.size_distribution == SizeDistribution::mono) return c.particles.radius;
  return 0.5 * grain_statistics(particles.radius).d50;
}

std::vector<double> cloud_radii(const Config& c) {
  const auto& p = c.particles;
  if (p.size_distribution == SizeDistribution::mono)
    return std::vector<double>(static_cast<std::size_t>(std::max<std::int64_t>(p.count, 0)),
                               p.radius);
  // Another stream than the positions' (random_cloud takes random.seed), so
  // that the sizes do not shift the positions' sequence.
  constexpr std::uint64_t kSizeStream = 0x9e3779b97f4a7c15ULL;
  std::vector<double> radii =
      draw_radii(gradation_of(p), p.count, static_cast<std::uint64_t>(c.random.seed) ^ kSizeStream);
  std::sort(radii.begin(), radii.end(), std::greater<>());
  return radii;
}

Material material_of(const Config& c) {
  const auto& p = c.particles;
  Material m;
  m.young = p.young;
  m.tangential_ratio = p.tangential_ratio;
  m.damping_ratio = p.restitution > 0.0 ? damping_ratio_of(p.restitution) : p.damping_ratio;
  m.wall_young = c.cell.wall_young;
  m.yade_dashpot = p.dashpot == Dashpot::yade;
  m.yade_shear = p.shear_geometry == ShearGeometry::yade;
  m.hertz_mindlin = p.contact_law == ContactLaw::hertz_mindlin;
  m.poisson = p.poisson;
  m.wall_poisson = c.cell.wall_poisson;
  m.mindlin_rescale = p.mindlin_rescale;
  m.rolling_friction = p.rolling_friction;
  m.rolling_damping = p.rolling_damping;
  return m;
}

void apply_config(const Config& c, Simulation& sim) {
  sim.particles.density = c.particles.density;
  sim.material = material_of(c);
  sim.servo = {c.servo.stress_damping, c.servo.memory, c.servo.max_velocity,
               c.servo.count_dashpots, c.servo.limit == ServoLimit::before_filter,
               c.servo.stiffness_interval, c.servo.strain_rule == StrainRule::yade};
  sim.dt = c.integrator.dt_fraction *
           (sim.material.hertz_mindlin
                ? hertz_critical_time_step(sim.particles, c.particles.young, c.particles.poisson)
                : critical_time_step(sim.particles, c.particles.young));
  sim.local_damping = c.integrator.local_damping;
  sim.wall_friction = c.cell.wall_friction;
  sim.max_strain_rate = c.servo.max_strain_rate;
  sim.cell.periodic = c.cell.boundary == Boundary::periodic;
  double r_min = INFINITY;
  for (const double r : sim.particles.radius) r_min = std::min(r_min, r);
  sim.neighbors = NeighborList(c.integrator.skin * r_min, c.integrator.reorder_every);
}

namespace {

// A periodic cell must stay wider than a sphere and its image's reach
// through the compaction: 2.1 largest diameters at the start.
constexpr double kPeriodicCellDiameters = 2.1;

void refuse_small_periodic_cell(const Simulation& sim) {
  const double diameter = 2.0 * largest_radius(sim.particles);
  if (!(sim.cell.length(0) >= kPeriodicCellDiameters * diameter))
    throw ConfigError(fmt::format(
        "cell.size = {} m: a periodic cell must be at least {} times the largest sphere "
        "diameter ({} m) on every axis, so that no sphere meets its own image",
        sim.cell.length(0), kPeriodicCellDiameters, diameter));
}

}  // namespace

Simulation build_simulation(const Config& c) {
  std::vector<Sphere> spheres;
  double size = c.cell.size;
  try {
    if (c.particles.initial_file.empty()) {
      const std::vector<double> radii = cloud_radii(c);
      if (c.cell.size.automatic) {
        double volume = 0.0;
        for (const double r : radii) volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
        size = auto_cell_size(volume);
      }
      spheres = random_cloud(radii, size, static_cast<std::uint64_t>(c.random.seed));
    } else {
      spheres = read_packing_csv(c.particles.initial_file, size,
                                 c.cell.boundary == Boundary::periodic);
    }
  } catch (const std::runtime_error& e) {
    throw ConfigError(fmt::format("{}: {}",
                                  c.particles.initial_file.empty() ? "particles.count"
                                                                   : "particles.initial_file",
                                  e.what()));
  }
  Simulation sim;
  sim.particles.resize(spheres.size());
  sim.particles.density = c.particles.density;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    sim.particles.set_sphere(i, spheres[i].position, spheres[i].radius);
    sim.particles.id[i] = static_cast<std::int32_t>(i);
  }
  sim.cell = Cell::cube(size, WallMode::Stress);
  apply_config(c, sim);
  if (sim.cell.periodic) refuse_small_periodic_cell(sim);
  return sim;
}

}  // namespace vt
