#include "config/test_program.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include <toml++/toml.h>

#include "config/key_registry.hpp"

namespace vt {

namespace {

struct KeyRule {
  StageKind kind;
  std::string_view name;    // in the stage
  std::string_view target;  // the registry key it sets; empty: the stage's own
};

// What each kind of stage may set. A stage key overrides its section's key
// for that stage alone; `friction` is the compaction's mu_0 in a
// compaction and mu elsewhere; a rest's servo limit is the shear's (a rest
// is a shear held still).
constexpr KeyRule kStageKeys[] = {
    {StageKind::compaction, "friction", "particles.compaction_friction"},
    {StageKind::compaction, "max_velocity", "compaction.max_velocity"},
    {StageKind::compaction, "approach_max_velocity", "compaction.approach_max_velocity"},
    {StageKind::compaction, "approach_within", "compaction.approach_within"},
    {StageKind::compaction, "stress_tolerance", "compaction.stress_tolerance"},
    {StageKind::compaction, "unbalanced_tolerance", "compaction.unbalanced_tolerance"},
    {StageKind::compaction, "max_time", "compaction.max_time"},
    {StageKind::compaction, "local_damping", "integrator.local_damping"},
    {StageKind::shear, "axial_strain", "shear.axial_strain"},
    {StageKind::shear, "inertial_number", "shear.inertial_number"},
    {StageKind::shear, "max_velocity", "shear.max_velocity"},
    {StageKind::shear, "friction", "particles.friction"},
    {StageKind::shear, "local_damping", "integrator.local_damping"},
    {StageKind::vibration, "mode", "vibration.mode"},
    {StageKind::vibration, "axis", "vibration.axis"},
    {StageKind::vibration, "amplitude", "vibration.amplitude"},
    {StageKind::vibration, "stress_amplitude", "vibration.stress_amplitude"},
    {StageKind::vibration, "frequency", "vibration.frequency"},
    {StageKind::vibration, "duration", "vibration.duration"},
    {StageKind::vibration, "periods", ""},
    {StageKind::vibration, "window_periods", "vibration.window_periods"},
    {StageKind::vibration, "strain_damping", "vibration.strain_damping"},
    {StageKind::vibration, "max_velocity", "vibration.max_velocity"},
    {StageKind::vibration, "friction", "particles.friction"},
    {StageKind::vibration, "local_damping", "integrator.local_damping"},
    {StageKind::rest, "duration", ""},
    {StageKind::rest, "max_velocity", "shear.max_velocity"},
    {StageKind::rest, "friction", "particles.friction"},
    {StageKind::rest, "local_damping", "integrator.local_damping"},
};

const KeyRule* find_key(StageKind kind, std::string_view name) {
  for (const KeyRule& key : kStageKeys)
    if (key.kind == kind && key.name == name) return &key;
  return nullptr;
}

// A stage key's value as a number, or nothing when it is not one (the
// section key it sets, if any, then refuses it with its own message).
std::optional<double> number_in(const StageSpec& stage, std::string_view name) {
  for (const StageSpec::Key& key : stage.keys)
    if (key.name == name) {
      try {
        const toml::table parsed = toml::parse("v = " + key.value);
        if (const auto value = parsed["v"].value<double>()) return *value;
      } catch (const toml::parse_error&) {
      }
      throw ConfigError(fmt::format("{}: key '{}' must be a number, got {}", key.where, name,
                                    key.value));
    }
  return std::nullopt;
}

const StageSpec::Key* key_named(const StageSpec& stage, std::string_view name) {
  for (const StageSpec::Key& key : stage.keys)
    if (key.name == name) return &key;
  return nullptr;
}

std::vector<PlannedStage> reference_program(const Config& config) {
  Config base = config;
  PlannedStage compaction{StageKind::compaction, base, 0.0, "compaction"};
  PlannedStage shear{StageKind::shear, base, 0.0, "shear"};
  shear.ends_at_point_a = true;
  PlannedStage last = config.vibration.enabled
                          ? PlannedStage{StageKind::vibration, base, config.vibration.duration,
                                         "vibration"}
                          : PlannedStage{StageKind::shear, base, config.vibration.duration,
                                         "shear past A"};
  last.windowed = true;
  return {compaction, shear, last};
}

// One stage of a config's list, checked; `sheared_to` is the largest
// target strain of the shears before it.
PlannedStage plan_stage(const Config& config, const StageSpec& spec, std::size_t index,
                        double sheared_to) {
  const std::string_view kind = name_of(spec.kind);
  // "file.toml:14: stage 3 (vibration)": where a message about the stage begins.
  const auto in_stage = [&](const std::string& place) {
    return fmt::format("{}stage {} ({})", place.empty() ? "" : place + ": ", index + 1, kind);
  };
  const std::string where = in_stage(spec.where);
  if (index == 0 && spec.kind != StageKind::compaction)
    throw ConfigError(fmt::format(
        "{}: a test program begins with a compaction (the specimen is made by compacting it)",
        where));
  if (index > 0 && spec.kind == StageKind::compaction)
    throw ConfigError(fmt::format(
        "{}: only the first stage may be a compaction (it makes the specimen and sets the "
        "reference lengths of the strains)",
        where));

  Config base = config;
  base.stages.clear();
  base.vibration.enabled = spec.kind == StageKind::vibration;
  std::vector<Setting> settings;
  for (const StageSpec::Key& key : spec.keys) {
    const KeyRule* known = find_key(spec.kind, key.name);
    if (known == nullptr)
      throw ConfigError(fmt::format("{}: key '{}' is not a {} stage's; it takes {}",
                                    in_stage(key.where), key.name, kind,
                                    stage_keys_text(spec.kind)));
    if (!known->target.empty())
      settings.push_back({std::string(known->target), key.value, in_stage(key.where)});
  }

  PlannedStage plan;
  plan.kind = spec.kind;
  plan.where = where;
  if (spec.kind == StageKind::vibration) {
    const StageSpec::Key* periods = key_named(spec, "periods");
    const StageSpec::Key* duration = key_named(spec, "duration");
    if (periods != nullptr && duration != nullptr)
      throw ConfigError(fmt::format("{}: periods and duration ({}) both set its length: give one",
                                    in_stage(periods->where), duration->where));
    if (periods != nullptr) {
      const double count = *number_in(spec, "periods");
      if (!(count > 0.0))
        throw ConfigError(fmt::format(
            "{}: periods = {} must be > 0: a vibration lasts at least part of a period",
            in_stage(periods->where), periods->value));
      const double frequency = number_in(spec, "frequency").value_or(base.vibration.frequency);
      settings.push_back({"vibration.duration", config_keys::toml_value(count / frequency),
                          in_stage(periods->where)});
    }
  }
  plan.config = apply_settings(base, settings);
  if (spec.kind == StageKind::vibration) {
    plan.duration = plan.config.vibration.duration;
    plan.windowed = true;
  }
  if (spec.kind == StageKind::rest) {
    const StageSpec::Key* given = key_named(spec, "duration");
    if (given == nullptr) throw ConfigError(fmt::format("{}: a rest needs its duration (s)", where));
    const double duration = *number_in(spec, "duration");
    if (!(duration > 0.0) || !std::isfinite(duration))
      throw ConfigError(fmt::format("{}: duration = {} s must be > 0", in_stage(given->where),
                                    given->value));
    plan.duration = duration;
  }
  if (spec.kind == StageKind::shear && !(plan.config.shear.axial_strain > sheared_to)) {
    const StageSpec::Key* target = key_named(spec, "axial_strain");
    throw ConfigError(fmt::format(
        "{}: axial_strain = {} is already passed: an earlier shear went to {} (the strains are "
        "counted from the end of the compaction; a shear goes on to a larger |eps_z|)",
        target != nullptr ? in_stage(target->where) : where,
        config_keys::toml_value(plan.config.shear.axial_strain),
        config_keys::toml_value(sheared_to)));
  }
  return plan;
}

}  // namespace

std::vector<PlannedStage> plan_program(const Config& config) {
  if (config.stages.empty()) return reference_program(config);
  std::vector<PlannedStage> program;
  double sheared_to = 0.0;
  bool vibrated_since_shear = false;
  for (std::size_t k = 0; k < config.stages.size(); ++k) {
    PlannedStage stage = plan_stage(config, config.stages[k], k, sheared_to);
    if (stage.kind == StageKind::shear) {
      stage.ends_at_point_a = sheared_to == 0.0;
      stage.recovers = sheared_to > 0.0 && vibrated_since_shear;
      sheared_to = stage.config.shear.axial_strain;
      vibrated_since_shear = false;
    }
    vibrated_since_shear = vibrated_since_shear || stage.kind == StageKind::vibration;
    const auto same_kind = std::count_if(program.begin(), program.end(), [&](const PlannedStage& s) {
      return s.kind == stage.kind;
    });
    stage.label = same_kind == 0 ? std::string(name_of(stage.kind))
                                 : fmt::format("{} {}", name_of(stage.kind), same_kind + 1);
    program.push_back(std::move(stage));
  }
  return program;
}

std::size_t stage_number(std::string_view key) {
  if (!key.starts_with("stage.")) return 0;
  key.remove_prefix(std::string_view("stage.").size());
  const std::string_view digits = key.substr(0, key.find('.'));
  if (digits.empty() || digits.size() > 6) return 0;
  std::size_t number = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return 0;
    number = number * 10 + static_cast<std::size_t>(c - '0');
  }
  return number;
}

const PlannedStage* last_vibration(const std::vector<PlannedStage>& program) {
  const auto last = std::find_if(program.rbegin(), program.rend(), [](const PlannedStage& s) {
    return s.kind == StageKind::vibration;
  });
  return last == program.rend() ? nullptr : &*last;
}

std::string stage_end_checkpoint(const std::vector<PlannedStage>& program, std::size_t index) {
  const PlannedStage& stage = program[index];
  if (index + 1 == program.size()) return "final";
  if (stage.kind == StageKind::compaction) return "end-compaction";
  if (stage.ends_at_point_a) return "point-A";
  std::string name = "end-" + stage.label;
  std::replace(name.begin(), name.end(), ' ', '-');
  return name;
}

std::string stage_keys_text(StageKind kind) {
  std::string text;
  for (const KeyRule& key : kStageKeys)
    if (key.kind == kind) text += fmt::format("{}{}", text.empty() ? "" : ", ", key.name);
  return text;
}

std::string_view stage_key_section_key(StageKind kind, std::string_view name) {
  const KeyRule* key = find_key(kind, name);
  return key != nullptr ? key->target : std::string_view();
}

}  // namespace vt
