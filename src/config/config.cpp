#include "config/config.hpp"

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

#include "base/limits.hpp"
#include "config/key_registry.hpp"
#include "config/test_program.hpp"

namespace vt {

using namespace config_keys;

namespace {

namespace fs = std::filesystem;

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
std::string_view expected_type(const LengthOrAuto&) { return "a number or \"auto\""; }
template <Choice C>
std::string expected_type(C) {
  return "one of " + choice_list<C>();
}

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

// One of the choice's names; a string of another name is refused here, with
// the key and where it was set.
template <Choice C>
bool assign(C& field, const toml::node& node, const KeyInfo& key, const std::string& where) {
  const auto* text = node.as_string();
  if (text == nullptr) return false;
  const auto choice = choice_named<C>(text->get());
  if (!choice)
    throw ConfigError(fmt::format("{}: {} = {} must be {}", where, key.name,
                                  toml_value(std::string(text->get())), choice_list<C>()));
  field = *choice;
  return true;
}

// A number, or the string "auto".
bool assign(LengthOrAuto& field, const toml::node& node) {
  if (const auto* text = node.as_string()) {
    if (text->get() != "auto") return false;
    field.automatic = true;
    return true;
  }
  double value = 0.0;
  if (!assign(value, node)) return false;
  field = value;
  return true;
}

// The others take no more than the node.
template <class Field>
bool assign(Field& field, const toml::node& node, const KeyInfo&, const std::string&) {
  return assign(field, node);
}

// Stores `node` in the key called `name`; false when there is no such key.
bool set_key(Config& config, std::string_view name, const toml::node& node,
             const std::string& where) {
  bool found = false;
  for_each_key(config, [&](const KeyInfo& key, auto& field) {
    if (key.name != name) return;
    found = true;
    if (!assign(field, node, key, where)) {
      throw ConfigError(fmt::format("{}: key '{}' must be {}, got {}", where, key.name,
                                    expected_type(field), type_name(node)));
    }
  });
  return found;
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
template <Choice C>
std::optional<std::string> range_problem(const KeyInfo&, C) {
  return std::nullopt;
}
std::optional<std::string> range_problem(const KeyInfo& key, const LengthOrAuto& value) {
  return value.automatic ? std::nullopt : range_problem(key, value.value);
}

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

// A stage key's value as TOML text, for its stage to apply.
std::string stage_value_text(const toml::node& node, const std::string& where,
                             std::string_view name) {
  if (const auto* v = node.as_floating_point()) return toml_value(v->get());
  if (const auto* v = node.as_integer()) return toml_value(v->get());
  if (const auto* v = node.as_boolean()) return toml_value(v->get());
  if (const auto* v = node.as_string()) return toml_value(std::string(v->get()));
  throw ConfigError(fmt::format("{}: key '{}' must be a number, a string or a boolean, got {}",
                                where, name, type_name(node)));
}

// The [[stage]] tables, in order: each its kind and its keys by name
// (test_program.cpp checks them against the kind).
std::vector<StageSpec> read_stages(const toml::node& node, const std::string& source_name,
                                   const std::string& where) {
  const toml::array* list = node.as_array();
  if (list == nullptr || !list->is_array_of_tables())
    throw ConfigError(fmt::format(
        "{}: key 'stage' must be a list of tables ([[stage]] with kind = ...), got {}", where,
        type_name(node)));
  std::vector<StageSpec> stages;
  for (const toml::node& element : *list) {
    const toml::table& table = *element.as_table();
    StageSpec stage;
    stage.where = fmt::format("{}:{}", source_name, table.source().begin.line);
    const std::string label = fmt::format("{}: stage {}", stage.where, stages.size() + 1);
    const toml::node* kind = table.get("kind");
    if (kind == nullptr)
      throw ConfigError(fmt::format("{}: a stage needs its kind, one of {}", label,
                                    choice_list<StageKind>()));
    const auto* name = kind->as_string();
    const auto parsed = name ? choice_named<StageKind>(name->get()) : std::nullopt;
    if (!parsed)
      throw ConfigError(fmt::format("{}: kind = {} must be {}", label,
                                    name ? toml_value(std::string(name->get())) : type_name(*kind),
                                    choice_list<StageKind>()));
    stage.kind = *parsed;
    for (auto&& [key, value] : table) {
      if (key.str() == "kind") continue;
      const std::string key_where = fmt::format("{}:{}", source_name, key.source().begin.line);
      stage.keys.push_back({std::string(key.str()),
                            stage_value_text(value, key_where, key.str()), key_where});
    }
    std::sort(stage.keys.begin(), stage.keys.end(),
              [](const StageSpec::Key& a, const StageSpec::Key& b) { return a.name < b.name; });
    stages.push_back(std::move(stage));
  }
  return stages;
}

// `--set stage.K.name=value`: the key of the program's K-th stage, set or
// replaced (test_program.cpp checks it against the stage's kind).
void apply_stage_setting(Config& config, const Setting& s) {
  const std::size_t index = stage_number(s.key);
  const auto dot = s.key.find('.', std::string_view("stage.").size());
  if (index == 0 || dot == std::string::npos || dot + 1 == s.key.size())
    throw ConfigError(fmt::format("{}: a stage's key is stage.K.name, K from 1", s.where));
  if (index > config.stages.size())
    throw ConfigError(fmt::format("{}: there is no stage {}: the test program has {} stage{}",
                                  s.where, index, config.stages.size(),
                                  config.stages.size() == 1 ? "" : "s"));
  const std::string name = s.key.substr(dot + 1);
  StageSpec& stage = config.stages[index - 1];
  const toml::table value = override_value(s.value);
  StageSpec::Key key{name, stage_value_text(*value.get("v"), s.where, name), s.where};
  if (name == "kind")
    throw ConfigError(fmt::format("{}: a stage's kind is its own: give another [[stage]] list",
                                  s.where));
  const auto at = std::lower_bound(stage.keys.begin(), stage.keys.end(), name,
                                   [](const StageSpec::Key& k, const std::string& n) { return k.name < n; });
  if (at != stage.keys.end() && at->name == name)
    *at = key;
  else
    stage.keys.insert(at, key);
}

void apply_setting(Config& config, const Setting& s, Origins& origins) {
  if (s.key.starts_with("stage.")) return apply_stage_setting(config, s);
  const toml::table value = override_value(s.value);
  if (!set_key(config, s.key, *value.get("v"), s.where)) throw unknown_key(s.where, s.key);
  origins[s.key] = s.where;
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

// Everything but the checks of keys against each other; `base_dir` (the config file's
// directory) is null for text that did not come from a file.
Config read_config(const std::string& toml_text, const std::string& source_name,
                   const std::vector<std::string>& overrides, const fs::path* base_dir,
                   Origins& origins) {
  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(source_name));
  } catch (const toml::parse_error& error) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", source_name,
                                  error.source().begin.line, error.source().begin.column,
                                  error.description()));
  }

  Config config;
  for (auto&& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const std::string where = fmt::format("{}:{}", source_name, section_key.source().begin.line);
    if (section == "stage") {
      config.stages = read_stages(section_node, source_name, where);
      continue;
    }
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
    apply_setting(config, {name, trim(std::string_view(assignment).substr(equals + 1)), where},
                  origins);
  }

  check_ranges(config, origins);
  return config;
}

}  // namespace

void config_keys::check_key_ranges(const Config& config) { check_ranges(config, {}); }

void validate(const Config& config) { validate_config(config, ""); }

Config apply_settings(const Config& base, const std::vector<Setting>& settings) {
  Config config = base;
  Origins origins;
  for (const Setting& s : settings) apply_setting(config, s, origins);
  check_ranges(config, origins);
  validate_config(config, "", origins);
  return config;
}

Config parse_config(const std::string& toml_text, const std::string& source_name,
                    const std::vector<std::string>& overrides) {
  Origins origins;
  Config config = read_config(toml_text, source_name, overrides, nullptr, origins);
  validate_config(config, source_name, origins);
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
  Origins origins;
  Config config = read_config(text.str(), path, overrides, &base_dir, origins);
  validate_config(config, path, origins);
  return config;
}

}  // namespace vt
