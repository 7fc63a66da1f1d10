// The checks of a config across its keys (each key's own range is checked
// as it is read, config.cpp): a sample that can be built in its cell, limits
// of memory and run length, the vibration's window, axis and mode.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "config_registry.hpp"
#include "vibrotriax/grain_sizes.hpp"
#include "vibrotriax/limits.hpp"
#include "vibrotriax/sample.hpp"

namespace vt::config_keys {

namespace {

namespace fs = std::filesystem;

// A random cloud of non-overlapping spheres cannot be generated denser than
// this solid fraction (random insertion jams well below dense packing).
constexpr double kMaxRandomCloudFraction = 0.30;

bool is_readable_file(const std::string& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) return false;
  return std::ifstream(path, std::ios::binary).good();
}

// The sizes a random cloud of `config` is drawn from.
struct CloudSizes {
  double r_min, r_max;
  double r_inertial;     // of the inertial number (inertial_radius)
  double sphere_volume;  // expected, m^3
  double cell_size;      // m, auto resolved with the expected volume
};

CloudSizes cloud_sizes(const Config& config, const std::string& where) {
  const auto& p = config.particles;
  Gradation curve;
  try {
    curve = gradation_of(p);
  } catch (const std::runtime_error& e) {
    throw ConfigError(fmt::format("{}particles.gradation_file: {}", where, e.what()));
  }
  CloudSizes s{0.5 * curve.diameter.front(), 0.5 * curve.diameter.back(),
               p.size_distribution == "mono" ? p.radius : 0.5 * passing_diameter(curve, 50.0),
               std::numbers::pi / 6.0 * mean_diameter_cubed(curve), config.cell.size};
  if (config.cell.size.automatic)
    s.cell_size = auto_cell_size(static_cast<double>(p.count) * s.sphere_volume);
  return s;
}

void check_size_distribution(const Config& config, bool sample_still_to_build,
                             const std::string& where) {
  const auto& p = config.particles;
  if (p.size_distribution != "mono" && p.size_distribution != "uniform" &&
      p.size_distribution != "gradation")
    throw ConfigError(fmt::format(
        "{}particles.size_distribution = {} must be \"mono\", \"uniform\" or \"gradation\"",
        where, toml_value(p.size_distribution)));
  if (p.size_distribution == "uniform" && !(p.radius_min > 0.0 && p.radius_max >= p.radius_min))
    throw ConfigError(fmt::format(
        "{}particles.radius_min = {} and particles.radius_max = {}: a \"uniform\" distribution "
        "needs 0 < radius_min <= radius_max",
        where, toml_value(p.radius_min), toml_value(p.radius_max)));
  if (p.size_distribution == "gradation") {
    if (p.gradation_file.empty())
      throw ConfigError(fmt::format(
          "{}particles.gradation_file is needed with particles.size_distribution = \"gradation\"",
          where));
    if (sample_still_to_build && !is_readable_file(p.gradation_file))
      throw ConfigError(fmt::format("{}particles.gradation_file: cannot read '{}'", where,
                                    p.gradation_file));
  }
}

// The random cloud's neighbour cells (NeighborList::bin): the particles'
// bounding box, at most cell.size wide, in cells of 2 r_max + skin r_min.
void check_cell_count(const Config& config, const CloudSizes& s, const std::string& where) {
  const double width = 2.0 * s.r_max + config.integrator.skin * s.r_min;
  const double per_axis = std::max(1.0, std::floor(s.cell_size / width));
  const double cells = per_axis * per_axis * per_axis;
  if (!(cells <= static_cast<double>(kMaxCells)))
    throw ConfigError(fmt::format(
        "{}cell.size = {} in neighbour cells of (2 + integrator.skin) * particles.radius = {:.3g} m "
        "needs {:.3g} cells, more than the limit of {} (memory): raise particles.radius or "
        "lower cell.size",
        where, toml_value(config.cell.size), width, cells, kMaxCells));
}

// An upper bound on the steps of the whole protocol: compaction up to its
// time limit, shear to point A, then vibration.duration (vibration, or the
// shear continued past A without it). A run that would need more than
// kMaxSteps is refused rather than left to run for ever.
void check_step_count(const Config& config, const CloudSizes& s, const std::string& where) {
  const auto& particles = config.particles;
  // dt = f dt_cr with dt_cr = r_min sqrt(rho / E) (SPEC 3).
  const double dt =
      config.integrator.dt_fraction * s.r_min * std::sqrt(particles.density / particles.young);
  const double shear_time = config.shear.axial_strain / shear_strain_rate(config, s.r_inertial);
  const double total_time = config.compaction.max_time + shear_time + config.vibration.duration;
  const double steps = total_time / dt;
  if (!(steps <= kMaxSteps))
    throw ConfigError(fmt::format(
        "{}the run could take {:.3g} time steps, more than the limit of {:.0e}: dt = {:.3g} s "
        "(integrator.dt_fraction * particles.radius * sqrt(particles.density / particles.young)) "
        "over compaction.max_time = {} s + {:.3g} s of shear to shear.axial_strain (at "
        "shear.inertial_number = {}) + vibration.duration = {} s",
        where, steps, kMaxSteps, dt, toml_value(config.compaction.max_time), shear_time,
        toml_value(config.shear.inertial_number), toml_value(config.vibration.duration)));
}

void check_random_cloud(const Config& config, const std::string& where) {
  const auto& particles = config.particles;
  const CloudSizes s = cloud_sizes(config, where);
  const bool mono = particles.size_distribution == "mono";
  const double diameter = 2.0 * s.r_max;
  if (s.cell_size <= diameter)
    throw ConfigError(fmt::format(
        "{}cell.size = {} must be larger than {} ({})", where, toml_value(config.cell.size),
        mono ? "one particle diameter" : "the largest particle diameter",
        mono ? "2 * particles.radius = " + toml_value(diameter) : toml_value(diameter) + " m"));
  const double fraction =
      static_cast<double>(particles.count) * s.sphere_volume / std::pow(s.cell_size, 3);
  if (fraction > kMaxRandomCloudFraction)
    throw ConfigError(fmt::format(
        "{}particles.count = {} spheres of {} fill {:.3f} of the cell (cell.size = {}); a random "
        "cloud can be generated only up to {}: lower particles.count or raise cell.size",
        where, particles.count,
        mono ? fmt::format("particles.radius = {}", toml_value(particles.radius))
             : std::string("the particles.size_distribution"),
        fraction, toml_value(config.cell.size), kMaxRandomCloudFraction));
  check_cell_count(config, s, where);
  check_step_count(config, s, where);
}

// The keys that name one of a few choices.
void check_choices(const Config& config, const std::string& where) {
  if (config.servo.limit != "after_filter" && config.servo.limit != "before_filter")
    throw ConfigError(fmt::format("{}servo.limit = {} must be \"after_filter\" or \"before_filter\"",
                                  where, toml_value(config.servo.limit)));
  if (config.particles.dashpot != "linear" && config.particles.dashpot != "yade")
    throw ConfigError(fmt::format("{}particles.dashpot = {} must be \"linear\" or \"yade\"", where,
                                  toml_value(config.particles.dashpot)));
}

void check_vibration(const Config& config, const std::string& where) {
  const auto& vibration = config.vibration;
  const double window = vibration.window_periods / vibration.frequency;
  if (vibration.enabled && window > vibration.duration)
    throw ConfigError(fmt::format(
        "{}vibration.window_periods = {} at vibration.frequency = {} Hz spans {} s, longer than "
        "vibration.duration = {} s",
        where, toml_value(vibration.window_periods), toml_value(vibration.frequency), window,
        toml_value(vibration.duration)));
  if (vibration.axis != "x" && vibration.axis != "y" && vibration.axis != "z")
    throw ConfigError(fmt::format("{}vibration.axis = {} must be \"x\", \"y\" or \"z\"", where,
                                  toml_value(vibration.axis)));
  if (vibration.mode != "strain_rate" && vibration.mode != "axial_stress")
    throw ConfigError(fmt::format(
        "{}vibration.mode = {} must be \"strain_rate\" or \"axial_stress\"", where,
        toml_value(vibration.mode)));
  // sigma_z at A is at least P (triaxial compression: sigma_z >= sigma_x =
  // sigma_y = P), so an amplitude below P keeps sigma_z(t) above zero.
  if (vibration.mode == "axial_stress" &&
      !(vibration.stress_amplitude < config.compaction.pressure))
    throw ConfigError(fmt::format(
        "{}vibration.stress_amplitude = {} Pa must be below compaction.pressure = {} Pa: sigma_z "
        "at point A is at least P, and sigma_z(t) = sigma_z,A + S sin(2 pi f_v t) must stay "
        "above zero",
        where, toml_value(vibration.stress_amplitude), toml_value(config.compaction.pressure)));
  if (vibration.mode == "axial_stress" && vibration.axis != "z")
    throw ConfigError(fmt::format(
        "{}vibration.mode = \"axial_stress\" drives the z walls: vibration.axis = {} must be \"z\"",
        where, toml_value(vibration.axis)));
}

}  // namespace

void validate_config(const Config& config, bool sample_still_to_build, const std::string& source) {
  check_key_ranges(config);
  const std::string where = source.empty() ? "" : source + ": ";
  const auto& particles = config.particles;
  check_size_distribution(config, sample_still_to_build, where);
  if (particles.initial_file.empty()) {
    // Only here: with an initial_file the radii (hence the cells and dt)
    // come from the file, which the cell list and the step loop then bound.
    // So do they when a saved sample came from a gradation file, which
    // need not exist any more.
    if (sample_still_to_build || particles.size_distribution != "gradation")
      check_random_cloud(config, where);
  } else if (config.cell.size.automatic) {
    throw ConfigError(fmt::format(
        "{}cell.size = \"auto\" sizes the cell of a random cloud; with particles.initial_file "
        "give the cell's side in m",
        where));
  } else if (sample_still_to_build && !is_readable_file(particles.initial_file)) {
    throw ConfigError(fmt::format("{}particles.initial_file: cannot read '{}'", where,
                                  particles.initial_file));
  }
  check_vibration(config, where);
  check_choices(config, where);
}

}  // namespace vt::config_keys
