#include "vibrotriax/config.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "vibrotriax/limits.hpp"

namespace vt {
namespace {

namespace fs = std::filesystem;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The values a number key accepts: an interval whose ends may be open, closed
// or absent.
struct Range {
  double low = -kInfinity;
  bool low_open = false;
  double high = kInfinity;
  bool high_open = false;
};

constexpr Range kAnyValue{};
constexpr Range kPositive{0.0, true};
constexpr Range kNonNegative{0.0, false};
// Bounded above by memory and the 32-bit slot indices (vibrotriax/limits.hpp).
constexpr Range kParticleCount{1.0, false, static_cast<double>(kMaxParticles), false};
constexpr Range kFraction{0.0, false, 1.0, true};      // [0, 1)
constexpr Range kOpenFraction{0.0, true, 1.0, true};   // (0, 1)

// A random cloud of non-overlapping spheres cannot be generated denser than
// this solid fraction (random insertion jams well below dense packing).
constexpr double kMaxRandomCloudFraction = 0.30;

struct KeyInfo {
  std::string_view name;         // "section.field"
  std::string_view unit;         // "1": dimensionless; "path": a file name; "": a flag
  Range range;
  std::string_view description;
};

// The registry: every key of Config, once, in the order to_toml writes them.
// Reading, overrides, to_toml, describe and validate all walk this list; the
// macro builds the name from the field itself so the two cannot drift apart.
// `visit(key, field)` gets the field as a (const) reference of its own type.
template <class AnyConfig, class Visitor>
void for_each_key(AnyConfig& config, Visitor&& visit) {
#define VT_KEY(section, field, unit, range, description) \
  visit(KeyInfo{#section "." #field, unit, range, description}, config.section.field)

  VT_KEY(particles, count, "1", kParticleCount, "number of spheres N");
  VT_KEY(particles, radius, "m", kPositive, "sphere radius r");
  VT_KEY(particles, density, "kg/m^3", kPositive, "sphere density rho");
  VT_KEY(particles, young, "Pa", kPositive, "normal Young modulus E_N of the spheres");
  VT_KEY(particles, tangential_ratio, "1", kNonNegative, "E_T / E_N");
  VT_KEY(particles, damping_ratio, "1", kNonNegative, "normal damping ratio beta_n");
  VT_KEY(particles, friction, "1", kNonNegative, "friction coefficient mu in shear and vibration");
  VT_KEY(particles, compaction_friction, "1", kNonNegative,
         "friction coefficient mu_0 during isotropic compression");
  VT_KEY(particles, initial_file, "path", kAnyValue,
         "CSV packing of x,y,z,r rows; empty: random cloud");
  VT_KEY(cell, size, "m", kPositive, "initial cube side L0");
  VT_KEY(cell, wall_friction, "1", kNonNegative, "wall friction coefficient");
  VT_KEY(cell, wall_young, "Pa", kPositive, "Young modulus of the walls");
  VT_KEY(compaction, pressure, "Pa", kPositive, "confining stress P, all phases");
  VT_KEY(compaction, stress_tolerance, "1", kPositive,
         "compaction ends when |sigma_i - P| / P is below this on every axis");
  VT_KEY(compaction, unbalanced_tolerance, "1", kPositive,
         "... and the unbalanced force ratio is below this");
  VT_KEY(compaction, max_time, "s", kPositive, "simulated time before compaction gives up");
  // Both filter weights below 1: stress_damping = 1 would freeze the walls,
  // memory >= 1 makes the filter T = (1 - s) delta + m T_prev diverge.
  VT_KEY(servo, stress_damping, "1", kFraction, "T = (1 - stress_damping) delta + memory T_prev");
  VT_KEY(servo, memory, "1", kFraction, "weight of the previous wall translation T_prev");
  VT_KEY(servo, max_velocity, "m/s", kPositive, "limit on the filtered wall velocity");
  VT_KEY(servo, count_dashpots, "", kAnyValue, "wall stiffness K_w + C_w / dt counts the dashpots");
  VT_KEY(integrator, dt_fraction, "1", kOpenFraction, "time step as a fraction of dt_cr");
  VT_KEY(integrator, local_damping, "1", kFraction, "Cundall local damping d; 0 disables it");
  VT_KEY(integrator, skin, "1", kPositive, "Verlet skin, in units of the smallest radius");
  VT_KEY(integrator, reorder_every, "builds", kNonNegative,
         "neighbour-list builds between renumberings of the particles in cell order; 0: never");
  VT_KEY(shear, inertial_number, "1", kPositive, "I = eps_dot (2 r) / sqrt(P / rho) of the shear");
  VT_KEY(shear, axial_strain, "1", kOpenFraction, "|eps_z| at point A, where vibration starts");
  VT_KEY(vibration, enabled, "", kAnyValue, "vibrate after point A");
  VT_KEY(vibration, amplitude, "1/s", kNonNegative, "axial strain-rate amplitude A_v");
  VT_KEY(vibration, frequency, "Hz", kPositive, "vibration frequency f_v");
  VT_KEY(vibration, duration, "s", kPositive, "length of the vibration phase");
  VT_KEY(vibration, window_periods, "periods", kPositive, "moving window for the mean at point B");
  VT_KEY(vibration, strain_damping, "1", kFraction, "Yade's lag on the wall velocity; 0: exact");
  VT_KEY(output, sample_every, "steps", kNonNegative, "steps between samples; 0: ~20 per period");
  VT_KEY(output, log_interval, "s", kPositive, "wall-clock time between plain log lines");
  VT_KEY(output, snapshot_every, "steps", kNonNegative,
         "steps between particle snapshots in snapshots.h5/.xdmf; 0: none");
  VT_KEY(output, snapshot_stage_ends, "", kAnyValue,
         "also a snapshot at the start and at each stage end");
  VT_KEY(output, snapshot_contacts, "", kAnyValue, "snapshots include the contact network");
  VT_KEY(random, seed, "1", kNonNegative, "seed of the random cloud");

#undef VT_KEY
}

std::string_view section_of(std::string_view name) { return name.substr(0, name.find('.')); }

std::string_view leaf_of(std::string_view name) {
  const auto dot = name.rfind('.');
  return dot == std::string_view::npos ? name : name.substr(dot + 1);
}

bool is_section(std::string_view name) {
  bool found = false;
  const Config config;
  for_each_key(config, [&](const KeyInfo& key, const auto&) {
    found = found || section_of(key.name) == name;
  });
  return found;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      diagonal = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitution});
    }
  }
  return row[b.size()];
}

// "; did you mean 'particles.radius'?" for a typo (or a key in the wrong
// section), "" when nothing is close.
std::string suggestion(std::string_view unknown) {
  std::string best;
  std::size_t best_distance = 3;  // more than two edits away is a guess, not a typo
  std::string same_leaf;
  const Config config;
  for_each_key(config, [&](const KeyInfo& key, const auto&) {
    for (std::string_view candidate : {key.name, section_of(key.name)}) {
      const std::size_t distance = edit_distance(unknown, candidate);
      if (distance < best_distance) {
        best_distance = distance;
        best = candidate;
      }
    }
    if (same_leaf.empty() && leaf_of(key.name) == leaf_of(unknown)) same_leaf = key.name;
  });
  if (best.empty()) best = same_leaf;
  return best.empty() ? "" : fmt::format("; did you mean '{}'?", best);
}

ConfigError unknown_key(const std::string& where, std::string_view name) {
  return ConfigError(fmt::format("{}: unknown key '{}'{}", where, name, suggestion(name)));
}

std::string_view type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "array";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::string_view expected_type(double) { return "a number (float)"; }
std::string_view expected_type(std::int64_t) { return "an integer"; }
std::string_view expected_type(bool) { return "a boolean (true or false)"; }
std::string_view expected_type(const std::string&) { return "a string"; }

// Each assign stores the node in the field if its TOML type fits.
bool assign(double& field, const toml::node& node) {
  if (const auto* value = node.as_floating_point()) {
    field = value->get();
    return true;
  }
  // `pressure = 40000` means 40000.0; the reverse is refused, since a
  // fractional count or seed would be silently truncated.
  if (const auto* value = node.as_integer()) {
    field = static_cast<double>(value->get());
    return true;
  }
  return false;
}

bool assign(std::int64_t& field, const toml::node& node) {
  const auto* value = node.as_integer();
  if (value) field = value->get();
  return value != nullptr;
}

bool assign(bool& field, const toml::node& node) {
  const auto* value = node.as_boolean();
  if (value) field = value->get();
  return value != nullptr;
}

bool assign(std::string& field, const toml::node& node) {
  const auto* value = node.as_string();
  if (value) field = value->get();
  return value != nullptr;
}

// Stores `node` in the key called `name`; false when there is no such key.
bool set_key(Config& config, std::string_view name, const toml::node& node,
             const std::string& where) {
  bool found = false;
  for_each_key(config, [&](const KeyInfo& key, auto& field) {
    if (key.name != name) return;
    found = true;
    if (!assign(field, node)) {
      throw ConfigError(fmt::format("{}: key '{}' must be {}, got {}", where, key.name,
                                    expected_type(field), type_name(node)));
    }
  });
  return found;
}

// TOML text of one value. Doubles use the shortest form that reads back to the
// same bits, and always look like a float: fmt writes 1e8 as "100000000",
// which TOML would read as an integer.
std::string toml_value(double value) {
  std::string text = fmt::format("{}", value);
  if (text.find_first_of(".en") == std::string::npos) text += ".0";  // 'n': nan, inf
  return text;
}

std::string toml_value(std::int64_t value) { return fmt::format("{}", value); }

std::string toml_value(bool value) { return value ? "true" : "false"; }

std::string toml_value(const std::string& value) {
  std::string text = "\"";
  for (const char c : value) {
    switch (c) {
      case '"': text += "\\\""; break;
      case '\\': text += "\\\\"; break;
      case '\n': text += "\\n"; break;
      case '\t': text += "\\t"; break;
      case '\r': text += "\\r"; break;
      default:
        // Other control characters are not allowed raw in a basic string.
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          text += fmt::format("\\u{:04X}", static_cast<unsigned char>(c));
        } else {
          text += c;
        }
    }
  }
  return text + "\"";
}

std::string range_text(const Range& range) {
  const bool has_low = range.low > -kInfinity;
  const bool has_high = range.high < kInfinity;
  if (has_low && has_high) {
    return fmt::format("in {}{}, {}{}", range.low_open ? '(' : '[', range.low, range.high,
                       range.high_open ? ')' : ']');
  }
  if (has_low) return fmt::format("{} {}", range.low_open ? ">" : ">=", range.low);
  return fmt::format("{} {}", range.high_open ? "<" : "<=", range.high);
}

template <class Number>
  requires std::is_arithmetic_v<Number>
std::optional<std::string> range_problem(const KeyInfo& key, Number value) {
  const auto x = static_cast<double>(value);
  if (!std::isfinite(x)) {
    return fmt::format("{} = {} must be a finite number", key.name, toml_value(value));
  }
  const Range& r = key.range;
  const bool above_low = r.low_open ? x > r.low : x >= r.low;
  const bool below_high = r.high_open ? x < r.high : x <= r.high;
  if (above_low && below_high) return std::nullopt;
  return fmt::format("{} = {} must be {}", key.name, toml_value(value), range_text(r));
}

std::optional<std::string> range_problem(const KeyInfo&, bool) { return std::nullopt; }
std::optional<std::string> range_problem(const KeyInfo&, const std::string&) { return std::nullopt; }

// Where each key's value came from ("file.toml:12", "--set key=value"), so a
// range error can point at the line that set it.
using Origins = std::map<std::string, std::string, std::less<>>;

void check_ranges(const Config& config, const Origins& origins) {
  for_each_key(config, [&](const KeyInfo& key, const auto& field) {
    if (const auto problem = range_problem(key, field)) {
      const auto origin = origins.find(key.name);
      throw ConfigError(origin == origins.end() ? *problem
                                                : fmt::format("{}: {}", origin->second, *problem));
    }
  });
}

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return "";
  const auto last = text.find_last_not_of(" \t");
  return std::string(text.substr(first, last - first + 1));
}

// The value of `--set key=value` as a TOML node: TOML syntax if it parses as
// exactly one value, else the text itself as a bare string.
toml::table override_value(const std::string& text) {
  try {
    toml::table parsed = toml::parse("v = " + text);
    if (parsed.size() == 1 && parsed.contains("v")) return parsed;
  } catch (const toml::parse_error&) {
    // not TOML: a bare string such as pack.csv
  }
  toml::table bare;
  bare.insert("v", text);
  return bare;
}

// Relative paths in a config file mean "next to the file", not "next to
// wherever the program was started".
void resolve_paths(Config& config, const fs::path& base_dir) {
  for_each_key(config, [&](const KeyInfo& key, auto& field) {
    if constexpr (std::is_same_v<std::decay_t<decltype(field)>, std::string>) {
      if (key.unit == "path" && !field.empty() && fs::path(field).is_relative()) {
        field = (base_dir / field).lexically_normal().string();
      }
    }
  });
}

// Everything but the cross-field checks; `base_dir` (the config file's
// directory) is null for text that did not come from a file.
Config read_config(const std::string& toml_text, const std::string& source_name,
                   const std::vector<std::string>& overrides, const fs::path* base_dir) {
  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(source_name));
  } catch (const toml::parse_error& error) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", source_name,
                                  error.source().begin.line, error.source().begin.column,
                                  error.description()));
  }

  Config config;
  Origins origins;
  for (auto&& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const std::string where = fmt::format("{}:{}", source_name, section_key.source().begin.line);
    if (!is_section(section)) throw unknown_key(where, section);
    const toml::table* table = section_node.as_table();
    if (table == nullptr) {
      throw ConfigError(fmt::format("{}: key '{}' must be a table ([{}]), got {}", where, section,
                                    section, type_name(section_node)));
    }
    for (auto&& [field_key, node] : *table) {
      const std::string name = section + "." + std::string(field_key.str());
      const std::string field_where =
          fmt::format("{}:{}", source_name, field_key.source().begin.line);
      if (!set_key(config, name, node, field_where)) throw unknown_key(field_where, name);
      origins[name] = field_where;
    }
  }
  // Before the overrides: a path given with --set is relative to the working
  // directory, as on any command line.
  if (base_dir != nullptr) resolve_paths(config, *base_dir);

  for (const std::string& assignment : overrides) {
    const std::string where = "--set " + assignment;
    const auto equals = assignment.find('=');
    const std::string name = trim(std::string_view(assignment).substr(0, equals));
    if (equals == std::string::npos || name.empty()) {
      throw ConfigError(fmt::format("{}: expected key=value, e.g. particles.count=500", where));
    }
    const toml::table value = override_value(trim(std::string_view(assignment).substr(equals + 1)));
    if (!set_key(config, name, *value.get("v"), where)) throw unknown_key(where, name);
    origins[name] = where;
  }

  check_ranges(config, origins);
  return config;
}

bool is_readable_file(const std::string& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) return false;
  return std::ifstream(path, std::ios::binary).good();
}

// The random cloud's neighbour cells (NeighborList::bin): the particles'
// bounding box, at most cell.size wide, in cells of 2 r + skin r.
void check_cell_count(const Config& config, const std::string& where) {
  const double radius = config.particles.radius;
  const double width = radius * (2.0 + config.integrator.skin);
  const double per_axis = std::max(1.0, std::floor(config.cell.size / width));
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
void check_step_count(const Config& config, const std::string& where) {
  const auto& particles = config.particles;
  // dt = f dt_cr with dt_cr = r sqrt(rho / E) (SPEC 3; equal spheres).
  const double dt = config.integrator.dt_fraction * particles.radius *
                    std::sqrt(particles.density / particles.young);
  // I = eps_dot (2 r) / sqrt(P / rho) (SPEC 5), as Protocol computes it.
  const double shear_rate = config.shear.inertial_number *
                            std::sqrt(config.compaction.pressure / particles.density) /
                            (2.0 * particles.radius);
  const double shear_time = config.shear.axial_strain / shear_rate;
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

// Cross-field checks; `source` (the file or text name, may be empty) starts
// every message, as it does for the single-key errors.
void validate_config(const Config& config, bool sample_still_to_build, const std::string& source) {
  check_ranges(config, {});
  const std::string where = source.empty() ? "" : source + ": ";

  const auto& particles = config.particles;
  const auto& cell = config.cell;
  if (particles.initial_file.empty()) {
    const double diameter = 2.0 * particles.radius;
    if (cell.size <= diameter) {
      throw ConfigError(fmt::format(
          "{}cell.size = {} must be larger than one particle diameter (2 * particles.radius = {})",
          where, toml_value(cell.size), toml_value(diameter)));
    }
    const double sphere_volume = 4.0 / 3.0 * std::numbers::pi * std::pow(particles.radius, 3);
    const double fraction =
        static_cast<double>(particles.count) * sphere_volume / std::pow(cell.size, 3);
    if (fraction > kMaxRandomCloudFraction) {
      throw ConfigError(fmt::format(
          "{}particles.count = {} spheres of particles.radius = {} fill {:.3f} of the cell "
          "(cell.size = {}); "
          "a random cloud can be generated only up to {}: lower particles.count or raise "
          "cell.size",
          where, particles.count, toml_value(particles.radius), fraction, toml_value(cell.size),
          kMaxRandomCloudFraction));
    }
    // Only here: with an initial_file the radii (hence the cells and dt)
    // come from the file, which the cell list and the step loop then bound.
    check_cell_count(config, where);
    check_step_count(config, where);
  } else if (sample_still_to_build && !is_readable_file(particles.initial_file)) {
    throw ConfigError(fmt::format("{}particles.initial_file: cannot read '{}'", where,
                                  particles.initial_file));
  }

  const auto& vibration = config.vibration;
  const double window = vibration.window_periods / vibration.frequency;
  if (vibration.enabled && window > vibration.duration) {
    throw ConfigError(fmt::format(
        "{}vibration.window_periods = {} at vibration.frequency = {} Hz spans {} s, longer than "
        "vibration.duration = {} s",
        where, toml_value(vibration.window_periods), toml_value(vibration.frequency), window,
        toml_value(vibration.duration)));
  }
}

}  // namespace

void validate(const Config& config) { validate_config(config, true, ""); }

Config parse_saved_config(const std::string& toml_text, const std::string& source_name,
                          const std::vector<std::string>& overrides) {
  Config config = read_config(toml_text, source_name, overrides, nullptr);
  validate_config(config, false, source_name);
  return config;
}

Config parse_config(const std::string& toml_text, const std::string& source_name,
                    const std::vector<std::string>& overrides) {
  Config config = read_config(toml_text, source_name, overrides, nullptr);
  validate_config(config, true, source_name);
  return config;
}

Config load_config(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream file(path, std::ios::binary);
  std::error_code error;
  if (!fs::is_regular_file(path, error) || !file) {
    throw ConfigError(fmt::format("cannot read config file '{}'", path));
  }
  std::ostringstream text;
  text << file.rdbuf();
  // Absolute, so the resolved path still holds when the config is saved with
  // the results and read from another directory.
  const fs::path base_dir = fs::absolute(path).parent_path();
  Config config = read_config(text.str(), path, overrides, &base_dir);
  validate_config(config, true, path);
  return config;
}

std::string to_toml(const Config& config) {
  // Align the unit comments: the widest `field = value` sets the column.
  std::size_t width = 0;
  for_each_key(config, [&](const KeyInfo& key, const auto& field) {
    width = std::max(width, leaf_of(key.name).size() + 3 + toml_value(field).size());
  });

  std::string text = "# vibrotriax configuration: every key, SI units in brackets.\n";
  std::string_view section;
  for_each_key(config, [&](const KeyInfo& key, const auto& field) {
    if (section_of(key.name) != section) {
      section = section_of(key.name);
      text += fmt::format("\n[{}]\n", section);
    }
    const std::string assignment = fmt::format("{} = {}", leaf_of(key.name), toml_value(field));
    const std::string unit = key.unit.empty() ? "" : fmt::format("[{}] ", key.unit);
    text += fmt::format("{:<{}}  # {}{}\n", assignment, width, unit, key.description);
  });
  return text;
}

std::vector<std::pair<std::string, std::string>> key_values(const Config& config) {
  std::vector<std::pair<std::string, std::string>> result;
  for_each_key(config, [&](const KeyInfo& key, const auto& field) {
    result.emplace_back(std::string(key.name), toml_value(field));
  });
  return result;
}

std::string describe(const Config& config) {
  std::size_t name_width = 0;
  std::size_t value_width = 0;
  std::size_t unit_width = 0;
  for_each_key(config, [&](const KeyInfo& key, const auto& field) {
    name_width = std::max(name_width, key.name.size());
    value_width = std::max(value_width, toml_value(field).size());
    unit_width = std::max(unit_width, key.unit.size() + 2);
  });

  std::string text;
  for_each_key(config, [&](const KeyInfo& key, const auto& field) {
    const std::string unit = key.unit.empty() ? "" : fmt::format("[{}]", key.unit);
    text += fmt::format("{:<{}} = {:<{}} {:<{}}  {}\n", key.name, name_width, toml_value(field),
                        value_width, unit, unit_width, key.description);
  });
  return text;
}

}  // namespace vt
