// A config as text: the TOML every run stores with its outputs, the lines of
// --dry-run and the table of docs/configuration.md, all walked from the key
// registry.
#include <algorithm>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "config/config.hpp"
#include "config/key_registry.hpp"

namespace vt {

using namespace config_keys;

std::string config_keys::range_text(const Range& range) {
  const bool has_low = range.low > -kInfinity;
  const bool has_high = range.high < kInfinity;
  if (has_low && has_high) {
    return fmt::format("in {}{}, {}{}", range.low_open ? '(' : '[', range.low, range.high,
                       range.high_open ? ')' : ']');
  }
  if (has_low) return fmt::format("{} {}", range.low_open ? ">" : ">=", range.low);
  return fmt::format("{} {}", range.high_open ? "<" : "<=", range.high);
}

namespace {

// The values a key takes, as the key table says it.
std::string values_text(const KeyInfo& key, double) {
  return key.range.low > -kInfinity || key.range.high < kInfinity ? range_text(key.range)
                                                                  : "any number";
}
std::string values_text(const KeyInfo& key, std::int64_t value) {
  return "an integer " + values_text(key, static_cast<double>(value));
}
std::string values_text(const KeyInfo&, bool) { return "`true`, `false`"; }
std::string values_text(const KeyInfo& key, const std::string&) {
  return key.unit == "path" ? "a file path" : "text";
}
std::string values_text(const KeyInfo& key, const LengthOrAuto& value) {
  return values_text(key, value.value) + ", or `\"auto\"`";
}
template <Choice C>
std::string values_text(const KeyInfo&, C) {
  std::string text;
  for (const std::string_view name : ChoiceNames<C>::names)
    text += fmt::format("{}`\"{}\"`", text.empty() ? "" : ", ", name);
  return text;
}

// A table cell: a '|' would end it.
std::string cell(std::string_view text) {
  std::string escaped;
  for (const char c : text) escaped += c == '|' ? std::string("\\|") : std::string(1, c);
  return escaped;
}

// The test program's keys as key_values has them: stage.K.kind, then the
// stage's own keys as written.
std::vector<std::pair<std::string, std::string>> stage_key_values(const Config& config) {
  std::vector<std::pair<std::string, std::string>> result;
  for (std::size_t k = 0; k < config.stages.size(); ++k) {
    const StageSpec& stage = config.stages[k];
    result.emplace_back(fmt::format("stage.{}.kind", k + 1), toml_value(stage.kind));
    for (const StageSpec::Key& key : stage.keys)
      result.emplace_back(fmt::format("stage.{}.{}", k + 1, key.name), key.value);
  }
  return result;
}

}  // namespace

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
  for (const StageSpec& stage : config.stages) {
    text += fmt::format("\n[[stage]]\nkind = {}\n", toml_value(stage.kind));
    for (const StageSpec::Key& key : stage.keys) text += fmt::format("{} = {}\n", key.name, key.value);
  }
  return text;
}

std::vector<std::pair<std::string, std::string>> key_values(const Config& config) {
  std::vector<std::pair<std::string, std::string>> result;
  for_each_key(config, [&](const KeyInfo& key, const auto& field) {
    result.emplace_back(std::string(key.name), toml_value(field));
  });
  for (auto& entry : stage_key_values(config)) result.push_back(std::move(entry));
  return result;
}

std::vector<KeyDifference> key_differences(const Config& before, const Config& after) {
  std::map<std::string, std::pair<std::string, std::string>> values;
  const std::string absent = "(not set)";
  for (auto& [key, value] : key_values(before)) values[key] = {value, absent};
  for (auto& [key, value] : key_values(after)) {
    auto [entry, inserted] = values.try_emplace(key, absent, value);
    if (!inserted) entry->second.second = value;
  }
  std::vector<KeyDifference> differences;
  for (auto& [key, pair] : values)
    if (pair.first != pair.second) differences.push_back({key, pair.first, pair.second});
  return differences;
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
  for (const auto& [name, value] : stage_key_values(config))
    text += fmt::format("{:<{}} = {}\n", name, name_width, value);
  return text;
}

std::string keys_markdown() {
  std::string text = "| key | default | unit | values | meaning |\n|---|---|---|---|---|\n";
  const Config defaults;
  for_each_key(defaults, [&](const KeyInfo& key, const auto& field) {
    text += fmt::format("| `{}` | `{}` | {} | {} | {} |\n", key.name, cell(toml_value(field)),
                        key.unit.empty() ? "" : cell(key.unit), cell(values_text(key, field)),
                        cell(key.description));
  });
  return text;
}

}  // namespace vt
