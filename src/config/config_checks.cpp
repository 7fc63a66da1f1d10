// The checks of a config across its keys (each key's own range is checked
// as it is read, config.cpp): the size distribution's keys, the vibration's
// window and the axis its mode can drive. A choice's name is checked as it
// is read. What needs the specimen (its files, whether it fits its cell,
// memory and run length) is checked in setup/specimen_checks.cpp.
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "config/key_registry.hpp"
#include "config/test_program.hpp"

namespace vt::config_keys {

namespace {

// Where a key was set, to begin a message about it ("file.toml:12: "), or
// to name it beside another (" (file.toml:12)"); the config's source where
// the key was not set (its default, or a config from code).
struct Where {
  const std::string& source;
  const Origins& origins;

  std::string operator()(std::string_view key) const {
    const auto origin = origins.find(key);
    if (origin != origins.end()) return origin->second + ": ";
    return source.empty() ? std::string() : source + ": ";
  }
  std::string beside(std::string_view key) const {
    const auto origin = origins.find(key);
    return origin == origins.end() ? std::string() : " (" + origin->second + ")";
  }
};

void check_size_distribution(const Config& config, const Where& where) {
  const auto& p = config.particles;
  if (p.size_distribution == SizeDistribution::uniform &&
      !(p.radius_min > 0.0 && p.radius_max >= p.radius_min))
    throw ConfigError(fmt::format(
        "{}particles.radius_min = {} and particles.radius_max = {}{}: a \"uniform\" "
        "distribution needs 0 < radius_min <= radius_max",
        where("particles.radius_min"), toml_value(p.radius_min), toml_value(p.radius_max),
        where.beside("particles.radius_max")));
  if (p.size_distribution == SizeDistribution::gradation && p.gradation_file.empty())
    throw ConfigError(fmt::format(
        "{}particles.gradation_file is needed with particles.size_distribution = \"gradation\"",
        where("particles.size_distribution")));
}

// The contact law's keys against each other: the damping given once, and
// Yade's dashpot only on its own (linear) law.
void check_contact_law(const Config& config, const Where& where) {
  const auto& p = config.particles;
  if (p.restitution > 0.0 && p.damping_ratio != Config::Particles{}.damping_ratio)
    throw ConfigError(fmt::format(
        "{}particles.restitution = {} and particles.damping_ratio = {}{}: give the damping one "
        "way, the restitution coefficient or the damping ratio",
        where("particles.restitution"), toml_value(p.restitution), toml_value(p.damping_ratio),
        where.beside("particles.damping_ratio")));
  if (p.contact_law == ContactLaw::hertz_mindlin && p.dashpot == Dashpot::yade)
    throw ConfigError(fmt::format(
        "{}particles.dashpot = \"yade\" is Yade's linear law's: with particles.contact_law = "
        "\"hertz_mindlin\"{} it must be \"linear\"",
        where("particles.dashpot"), where.beside("particles.contact_law")));
  // One Yade function gives both (ScGeom::getIncidentVel): its shear
  // geometry without its dashpot is no code's law.
  if (p.shear_geometry == ShearGeometry::yade && p.dashpot != Dashpot::yade)
    throw ConfigError(fmt::format(
        "{}particles.shear_geometry = \"yade\" needs particles.dashpot = \"yade\"{} (both are "
        "Yade's ScGeom::getIncidentVel)",
        where("particles.shear_geometry"), where.beside("particles.dashpot")));
}

// A periodic cell has no walls: their keys would be silently unused. Set
// to their defaults they are not refused, since every config that to_toml
// writes (results, checkpoints, sweep cases) lists every key.
void check_boundary(const Config& config, const Where& where) {
  if (config.cell.boundary != Boundary::periodic) return;
  const Config::Cell defaults;
  const auto& c = config.cell;
  const std::pair<std::string_view, bool> wall_keys[] = {
      {"cell.wall_friction", c.wall_friction != defaults.wall_friction},
      {"cell.wall_friction_rule", c.wall_friction_rule != defaults.wall_friction_rule},
      {"cell.wall_young", c.wall_young != defaults.wall_young},
      {"cell.wall_poisson", c.wall_poisson != defaults.wall_poisson}};
  for (const auto& [key, set] : wall_keys)
    if (set)
      throw ConfigError(fmt::format(
          "{}{} is a wall's: with cell.boundary = \"periodic\"{} there are no walls (remove it)",
          where(key), key, where.beside("cell.boundary")));
  if (config.particles.initial_file.empty() && config.particles.count > kMaxPeriodicParticles)
    throw ConfigError(fmt::format(
        "{}particles.count = {} is more than a periodic cell holds ({}, base/limits.hpp){}",
        where("particles.count"), config.particles.count, kMaxPeriodicParticles,
        where.beside("cell.boundary")));
}

void check_vibration(const Config& config, const Where& where) {
  const auto& vibration = config.vibration;
  const double window = vibration.window_periods / vibration.frequency;
  // A test program checks each vibration stage's own (its keys applied).
  if (vibration.enabled && config.stages.empty() && window > vibration.duration)
    throw ConfigError(fmt::format(
        "{}vibration.window_periods = {} at vibration.frequency = {} Hz{} spans {} s, longer "
        "than vibration.duration = {} s{}",
        where("vibration.window_periods"), toml_value(vibration.window_periods),
        toml_value(vibration.frequency), where.beside("vibration.frequency"), window,
        toml_value(vibration.duration), where.beside("vibration.duration")));
  // sigma_z at A is at least P (triaxial compression: sigma_z >= sigma_x =
  // sigma_y = P), so an amplitude below P keeps sigma_z(t) above zero.
  const bool axial_stress = vibration.mode == VibrationMode::axial_stress;
  if (axial_stress && !(vibration.stress_amplitude < config.compaction.pressure))
    throw ConfigError(fmt::format(
        "{}vibration.stress_amplitude = {} Pa must be below compaction.pressure = {} Pa{}: "
        "sigma_z at point A is at least P, and sigma_z(t) = sigma_z,A + S sin(2 pi f_v t) must "
        "stay above zero",
        where("vibration.stress_amplitude"), toml_value(vibration.stress_amplitude),
        toml_value(config.compaction.pressure), where.beside("compaction.pressure")));
  if (axial_stress && vibration.axis != Axis::z)
    throw ConfigError(fmt::format(
        "{}vibration.mode = \"axial_stress\" drives the z walls: vibration.axis = {}{} must be "
        "\"z\"",
        where("vibration.mode"), toml_value(vibration.axis), where.beside("vibration.axis")));
}

}  // namespace

void validate_config(const Config& config, const std::string& source, const Origins& origins) {
  check_key_ranges(config);
  const Where where{source, origins};
  check_size_distribution(config, where);
  if (!config.particles.initial_file.empty() && config.cell.size.automatic)
    throw ConfigError(fmt::format(
        "{}cell.size = \"auto\" sizes the cell of a random cloud; with particles.initial_file{} "
        "give the cell's side in m",
        where("cell.size"), where.beside("particles.initial_file")));
  check_contact_law(config, where);
  check_boundary(config, where);
  check_vibration(config, where);
  if (!config.stages.empty()) plan_program(config);  // each stage's keys, checked as it is planned
}

}  // namespace vt::config_keys
