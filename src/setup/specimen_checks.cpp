#include "setup/specimen_checks.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "base/limits.hpp"
#include "config/key_registry.hpp"
#include "config/test_program.hpp"
#include "setup/grain_sizes.hpp"
#include "setup/specimen.hpp"

namespace vt {

using config_keys::toml_value;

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
               p.size_distribution == SizeDistribution::mono ? p.radius : 0.5 * passing_diameter(curve, 50.0),
               std::numbers::pi / 6.0 * mean_diameter_cubed(curve), config.cell.size};
  if (config.cell.size.automatic)
    s.cell_size = auto_cell_size(static_cast<double>(p.count) * s.sphere_volume);
  return s;
}

// The random cloud's neighbour bins (NeighborList::bin): the particles'
// bounding box, at most cell.size wide, in bins of 2 r_max + skin r_min.
void check_bin_count(const Config& config, const CloudSizes& s, const std::string& where) {
  const double width = 2.0 * s.r_max + config.integrator.skin * s.r_min;
  const double per_axis = std::max(1.0, std::floor(s.cell_size / width));
  const double bins = per_axis * per_axis * per_axis;
  if (!(bins <= static_cast<double>(kMaxBins)))
    throw ConfigError(fmt::format(
        "{}cell.size = {} in neighbour bins of (2 + integrator.skin) * particles.radius = {:.3g} m "
        "needs {:.3g} bins, more than the limit of {} (memory): raise particles.radius or "
        "lower cell.size",
        where, toml_value(config.cell.size), width, bins, kMaxBins));
}

// The same bound for a test program: each compaction up to its time
// limit, each shear from the previous target to its own, each timed stage
// for its duration.
void check_program_steps(const Config& config, const CloudSizes& s, double dt,
                         const std::string& where) {
  double total_time = 0.0, sheared_to = 0.0;
  for (const PlannedStage& stage : plan_program(config)) {
    const Config& c = stage.config;
    if (stage.kind == StageKind::compaction) total_time += c.compaction.max_time;
    if (stage.kind == StageKind::shear) {
      total_time += (c.shear.axial_strain - sheared_to) / shear_strain_rate(c, s.r_inertial);
      sheared_to = c.shear.axial_strain;
    }
    total_time += stage.duration;
  }
  const double steps = total_time / dt;
  if (!(steps <= kMaxSteps))
    throw ConfigError(fmt::format(
        "{}the test program could take {:.3g} time steps, more than the limit of {:.0e}: dt = "
        "{:.3g} s over {:.3g} s of its stages (compactions at their compaction.max_time, shears "
        "at their inertial number, vibrations and rests for their durations)",
        where, steps, kMaxSteps, dt, total_time));
}

// An upper bound on the steps of the whole protocol: compaction up to its
// time limit, shear to point A, then vibration.duration (vibration, or the
// shear continued past A without it). A run that would need more than
// kMaxSteps is refused rather than left to run for ever.
void check_step_count(const Config& config, const CloudSizes& s, const std::string& where) {
  const auto& particles = config.particles;
  // dt = f dt_cr with dt_cr = r_min sqrt(rho / E) (docs/model.md section 3).
  const double dt =
      config.integrator.dt_fraction * s.r_min * std::sqrt(particles.density / particles.young);
  if (!config.stages.empty()) return check_program_steps(config, s, dt, where);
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
  const bool mono = particles.size_distribution == SizeDistribution::mono;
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
  check_bin_count(config, s, where);
  check_step_count(config, s, where);
}

}  // namespace

void check_specimen(const Config& config, SpecimenFiles files, const std::string& source) {
  const std::string where = source.empty() ? "" : source + ": ";
  const auto& particles = config.particles;
  const bool to_read = files == SpecimenFiles::to_read;
  if (to_read && particles.size_distribution == SizeDistribution::gradation &&
      !is_readable_file(particles.gradation_file))
    throw ConfigError(fmt::format("{}particles.gradation_file: cannot read '{}'", where,
                                  particles.gradation_file));
  if (particles.initial_file.empty()) {
    // Only here: with an initial_file the radii (hence the bins and dt)
    // come from the file, which the bins and the step loop then bound.
    // So do they when a saved specimen came from a gradation file, which
    // need not exist any more.
    if (to_read || particles.size_distribution != SizeDistribution::gradation) check_random_cloud(config, where);
  } else if (to_read && !is_readable_file(particles.initial_file)) {
    throw ConfigError(fmt::format("{}particles.initial_file: cannot read '{}'", where,
                                  particles.initial_file));
  }
}

Config load_run_config(const std::string& path, const std::vector<std::string>& overrides) {
  Config config = load_config(path, overrides);
  check_specimen(config, SpecimenFiles::to_read, path);
  return config;
}

Config parse_saved_config(const std::string& toml_text, const std::string& source_name,
                          const std::vector<std::string>& overrides) {
  Config config = parse_config(toml_text, source_name, overrides);
  check_specimen(config, SpecimenFiles::read_already, source_name);
  return config;
}

}  // namespace vt
