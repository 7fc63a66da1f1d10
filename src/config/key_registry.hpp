// The key registry of Config: every key once, with its unit, its range and
// its description, walked by reading, overrides, to_toml, describe and the
// checks. Internal to the config files.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>

#include <fmt/format.h>

#include "base/limits.hpp"
#include "config/config.hpp"

namespace vt::config_keys {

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
// Bounded above by memory and the 32-bit slot indices (base/limits.hpp).
constexpr Range kParticleCount{1.0, false, static_cast<double>(kMaxParticles), false};
constexpr Range kFraction{0.0, false, 1.0, true};      // [0, 1)
constexpr Range kOpenFraction{0.0, true, 1.0, true};   // (0, 1)
constexpr Range kClosedFraction{0.0, false, 1.0, false};  // [0, 1]
// A stable isotropic solid's: -1 < nu < 1/2.
constexpr Range kPoisson{-1.0, true, 0.5, true};
constexpr Range kAtLeastOne{1.0, false};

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
  VT_KEY(particles, radius, "m", kPositive, "sphere radius r (size_distribution \"mono\")");
  VT_KEY(particles, size_distribution, "", kAnyValue,
         "\"mono\", \"uniform\" (radius_min..radius_max) or \"gradation\" (gradation_file)");
  VT_KEY(particles, radius_min, "m", kNonNegative, "smallest radius of a \"uniform\" distribution");
  VT_KEY(particles, radius_max, "m", kNonNegative, "largest radius of a \"uniform\" distribution");
  VT_KEY(particles, gradation_file, "path", kAnyValue,
         "CSV of diameter [m], percent passing by mass, for \"gradation\"");
  VT_KEY(particles, density, "kg/m^3", kPositive, "sphere density rho");
  VT_KEY(particles, young, "Pa", kPositive, "normal Young modulus E_N of the spheres");
  VT_KEY(particles, tangential_ratio, "1", kNonNegative, "E_T / E_N");
  VT_KEY(particles, damping_ratio, "1", kNonNegative, "normal damping ratio beta_n");
  VT_KEY(particles, friction, "1", kNonNegative, "friction coefficient mu in shear and vibration");
  VT_KEY(particles, compaction_friction, "1", kNonNegative,
         "friction coefficient mu_0 during isotropic compression");
  VT_KEY(particles, initial_file, "path", kAnyValue,
         "CSV packing of x,y,z,r rows; empty: random cloud");
  VT_KEY(particles, dashpot, "", kAnyValue,
         "\"linear\": c_n v_n; \"yade\": c_n v_n (R_a + R_b) / (R_a + R_b - u_n), Yade's default");
  VT_KEY(particles, shear_geometry, "", kAnyValue,
         "\"contact_point\" or \"yade\": ScGeom's shear increment and rotation (with dashpot "
         "\"yade\")");
  VT_KEY(particles, contact_law, "", kAnyValue,
         "\"linear\" (spring-dashpot) or \"hertz_mindlin\" (Hertz, Mindlin, restitution damping)");
  VT_KEY(particles, poisson, "1", kPoisson, "Poisson ratio nu of the spheres (hertz_mindlin)");
  VT_KEY(particles, restitution, "1", kClosedFraction,
         "restitution coefficient e of a normal impact; 0: from damping_ratio");
  VT_KEY(particles, mindlin_rescale, "", kAnyValue,
         "hertz_mindlin: the stored tangential force scaled by a / a_prev on unloading");
  VT_KEY(particles, rolling_friction, "1", kNonNegative,
         "rolling resistance coefficient mu_r (torque cap mu_r R* |F_n|); 0: none");
  VT_KEY(particles, rolling_damping, "1", kNonNegative,
         "damping ratio of the rolling resistance's viscous part");
  VT_KEY(cell, boundary, "", kAnyValue,
         "\"walls\" (six servo-controlled walls) or \"periodic\" (a periodic box, no walls)");
  VT_KEY(cell, size, "m", kPositive,
         "initial cube side L0, or \"auto\": the reference's initial solid fraction 0.1862");
  VT_KEY(cell, wall_friction, "1", kNonNegative, "wall friction coefficient");
  VT_KEY(cell, wall_friction_rule, "", kAnyValue,
         "\"wall\" (wall_friction in every stage) or \"yade\" (the smaller of it and the stage's sphere friction)");
  VT_KEY(cell, wall_young, "Pa", kPositive, "Young modulus of the walls");
  VT_KEY(cell, wall_poisson, "1", kPoisson, "Poisson ratio of the walls (hertz_mindlin)");
  VT_KEY(compaction, pressure, "Pa", kPositive, "confining stress P, all phases");
  VT_KEY(compaction, stress_tolerance, "1", kPositive,
         "compaction ends when |sigma_i - P| / P is below this on every axis");
  VT_KEY(compaction, unbalanced_tolerance, "1", kPositive,
         "... and the unbalanced force ratio is below this");
  VT_KEY(compaction, max_time, "s", kPositive, "simulated time before compaction gives up");
  VT_KEY(compaction, max_velocity, "m/s", kNonNegative,
         "the servo's velocity limit in compaction; 0: servo.max_velocity");
  VT_KEY(compaction, approach_max_velocity, "m/s", kNonNegative,
         "the limit once every axis is within approach_within P of P; 0: none");
  VT_KEY(compaction, approach_within, "1", kOpenFraction,
         "|sigma_i - P| / P on every axis from which approach_max_velocity applies");
  // Both filter weights below 1: stress_damping = 1 would freeze the walls,
  // memory >= 1 makes the filter T = (1 - s) delta + m T_prev diverge.
  VT_KEY(servo, stress_damping, "1", kFraction, "T = (1 - stress_damping) delta + memory T_prev");
  VT_KEY(servo, memory, "1", kFraction, "weight of the previous wall translation T_prev");
  VT_KEY(servo, max_velocity, "m/s", kPositive, "the wall velocity limit of every stage");
  VT_KEY(servo, count_dashpots, "", kAnyValue, "wall stiffness K_w + C_w / dt counts the dashpots");
  VT_KEY(servo, limit, "", kAnyValue,
         "\"after_filter\" (the filtered motion) or \"before_filter\" (the raw correction, Yade's)");
  VT_KEY(servo, stiffness_interval, "steps", kAtLeastOne,
         "steps between refreshes of the wall stiffness (and in the first 100), Yade's 10; 1: every step");
  VT_KEY(servo, strain_rule, "", kAnyValue,
         "strain-controlled walls: \"exact\" (exp of the strain) or \"yade\" (rate x length, forward Euler)");
  VT_KEY(servo, max_strain_rate, "1/s", kNonNegative,
         "periodic cell: a cap on |L_kk| of the stress-controlled axes; 0: the face velocity limit alone");
  VT_KEY(integrator, dt_fraction, "1", kOpenFraction, "time step as a fraction of dt_cr");
  VT_KEY(integrator, local_damping, "1", kFraction, "Cundall local damping d; 0 disables it");
  VT_KEY(integrator, skin, "1", kPositive, "Verlet skin, in units of the smallest radius");
  VT_KEY(integrator, reorder_every, "builds", kNonNegative,
         "neighbour-list builds between renumberings of the particles in cell order; 0: never");
  VT_KEY(shear, inertial_number, "1", kPositive, "I = eps_dot (2 r) / sqrt(P / rho) of the shear");
  VT_KEY(shear, axial_strain, "1", kOpenFraction, "|eps_z| at point A, where vibration starts");
  VT_KEY(shear, max_velocity, "m/s", kNonNegative,
         "the lateral servo's velocity limit in shear; 0: servo.max_velocity");
  VT_KEY(vibration, enabled, "", kAnyValue, "vibrate after point A");
  VT_KEY(vibration, amplitude, "1/s", kNonNegative, "axial strain-rate amplitude A_v");
  VT_KEY(vibration, frequency, "Hz", kPositive, "vibration frequency f_v");
  VT_KEY(vibration, duration, "s", kPositive, "length of the vibration phase");
  VT_KEY(vibration, window_periods, "periods", kPositive, "moving window for the mean at point B");
  VT_KEY(vibration, strain_damping, "1", kFraction, "Yade's lag on the wall velocity; 0: exact");
  VT_KEY(vibration, axis, "", kAnyValue, "the wall pair that vibrates: \"x\", \"y\" or \"z\"");
  VT_KEY(vibration, mode, "", kAnyValue,
         "\"strain_rate\" (A_v), \"axial_stress\" (stress_amplitude about sigma_z at A) or "
         "\"pulse\" (one period of A_v, then held: vibrotriax modes)");
  VT_KEY(vibration, stress_amplitude, "Pa", kNonNegative,
         "amplitude S of sigma_z(t) = sigma_z,A + S sin(2 pi f_v t), mode \"axial_stress\"");
  VT_KEY(vibration, max_velocity, "m/s", kNonNegative,
         "the servo's velocity limit in vibration; 0: servo.max_velocity");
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

// What a key holds, by the type of its field.
enum class KeyKind { Unknown, Number, Integer, Flag, Text };

inline KeyKind key_kind(std::string_view name) {
  KeyKind kind = KeyKind::Unknown;
  Config config;
  for_each_key(config, [&](const KeyInfo& key, auto& field) {
    using Field = std::decay_t<decltype(field)>;
    if (key.name != name) return;
    if constexpr (std::is_same_v<Field, std::int64_t>) kind = KeyKind::Integer;
    else if constexpr (std::is_same_v<Field, bool>) kind = KeyKind::Flag;
    else if constexpr (std::is_same_v<Field, std::string> || Choice<Field>) kind = KeyKind::Text;
    else kind = KeyKind::Number;  // double, or a length that may be "auto"
  });
  return kind;
}

inline std::string_view section_of(std::string_view name) { return name.substr(0, name.find('.')); }

inline std::string_view leaf_of(std::string_view name) {
  const auto dot = name.rfind('.');
  return dot == std::string_view::npos ? name : name.substr(dot + 1);
}

// TOML text of one value. Doubles use the shortest form that reads back to the
// same bits, and always look like a float: fmt writes 1e8 as "100000000",
// which TOML would read as an integer.
inline std::string toml_value(double value) {
  std::string text = fmt::format("{}", value);
  if (text.find_first_of(".en") == std::string::npos) text += ".0";  // 'n': nan, inf
  return text;
}

inline std::string toml_value(std::int64_t value) { return fmt::format("{}", value); }

inline std::string toml_value(bool value) { return value ? "true" : "false"; }

inline std::string toml_value(const std::string& value) {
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

template <Choice C>
std::string toml_value(C choice) {
  return toml_value(std::string(name_of(choice)));
}

inline std::string toml_value(const LengthOrAuto& value) {
  return value.automatic ? std::string("\"auto\"") : toml_value(value.value);
}

// A range as a message says it: "> 0", "in [0, 1)".
std::string range_text(const Range& range);

// Every key's value in its range (ConfigError naming the key).
void check_key_ranges(const Config& config);

// Where each key's value came from ("file.toml:12", "--set key=value"), so an
// error can point at the line that set it.
using Origins = std::map<std::string, std::string, std::less<>>;

// The checks of keys against each other (config_checks.cpp). A message
// begins with where the key it is about was set (`origins`), else with
// `source`, where the config came from ("file: "), and names where the
// other keys were set.
void validate_config(const Config& config, const std::string& source,
                     const Origins& origins = {});

}  // namespace vt::config_keys
