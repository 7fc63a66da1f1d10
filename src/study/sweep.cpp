#include "study/sweep.hpp"

#include "config/test_program.hpp"

#include <numbers>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "setup/specimen_checks.hpp"

namespace vt {

std::string_view values_key(SweepForm form) {
  switch (form) {
    case SweepForm::grid: return "grid";
    case SweepForm::zip: return "zip";
    case SweepForm::amplitude: return "amplitudes";
    case SweepForm::frequency: return "frequencies";
  }
  return "grid";
}

std::string value_text(const std::string& toml_value) {
  try {
    const toml::table parsed = toml::parse("v = " + toml_value);
    if (const auto* text = parsed.get("v")->as_string()) return text->get();
  } catch (const toml::parse_error&) {
    // a bare word: the string itself
  }
  return toml_value;
}

double SweepCase::strain_amplitude() const {
  return amplitude / (2.0 * std::numbers::pi * frequency);
}

double SweepCase::acceleration_amplitude() const {
  return amplitude * 2.0 * std::numbers::pi * frequency;
}

std::string SweepCase::name() const {
  std::string text = fmt::format("case {} (seed {}", index, seed);
  for (const Setting& v : values) text += fmt::format(", {} = {}", v.key, value_text(v.value));
  return text + ")";
}

std::vector<std::string> Sweep::key_names() const {
  std::vector<std::string> names;
  for (const SweepKey& key : keys) names.push_back(key.name);
  return names;
}

Config Sweep::base_config(std::int64_t seed) const {
  Config c = base;
  c.random.seed = seed;
  // The reference's base goes on past A without vibration (the curve
  // without it); a test program's runs its own stages and stops at A.
  if (fork_point == ProtocolPoint::PointA && c.stages.empty()) c.vibration.enabled = false;
  return c;
}

bool Sweep::base_stops_at_fork() const {
  return fork_point == ProtocolPoint::EndOfCompaction || !base.stages.empty();
}

std::string Sweep::fork_text() const {
  if (fork_stage < 0) return point_name(fork_point);
  return "the end of " + plan_program(base)[static_cast<std::size_t>(fork_stage)].label;
}

std::string Sweep::fork_checkpoint() const {
  if (fork_stage >= 0)
    return stage_end_checkpoint(plan_program(base), static_cast<std::size_t>(fork_stage));
  if (fork_point == ProtocolPoint::PointA) return "point-A";
  if (fork_point == ProtocolPoint::EndOfCompaction) return "end-compaction";
  return "";
}

bool Sweep::shares_point_a() const {
  if (fork_point != ProtocolPoint::EndOfCompaction) return false;
  for (const SweepKey& key : keys)
    if (matters_from(key.name, base) >= ProtocolPoint::PointA) return true;
  return false;
}

Config Sweep::shear_config(const SweepCase& sc) const {
  std::vector<Setting> settings = fixed;
  settings.push_back({"random.seed", std::to_string(sc.seed), path + ": sweep.seeds"});
  for (const Setting& s : sc.values)
    if (matters_from(s.key, base) < ProtocolPoint::PointA) settings.push_back(s);
  Config config = apply_settings(base, settings);
  // It stops at A (ensure_point_a); the reference's keeps its old config.
  if (config.stages.empty()) config.vibration.enabled = false;
  return config;
}

Config Sweep::case_config(const SweepCase& sc) const {
  std::vector<Setting> settings = fixed;
  settings.push_back({"random.seed", std::to_string(sc.seed), path + ": sweep.seeds"});
  settings.insert(settings.end(), sc.values.begin(), sc.values.end());
  Config config = apply_settings(base, settings);
  check_specimen(config, SpecimenFiles::to_read);
  return config;
}

}  // namespace vt
