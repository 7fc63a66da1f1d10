// Reading a sweep file: [sweep] with base, set, grid or zip (or the first
// form's vary and its values), seeds. Every error names the file, the line
// and the key, and is found before anything runs: each case's config is
// built and validated here.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <set>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "config/key_registry.hpp"
#include "config/test_program.hpp"
#include "setup/specimen_checks.hpp"
#include "study/single_table.hpp"
#include "study/sweep.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

using config_keys::toml_value;

class SweepReader {
 public:
  SweepReader(const std::string& path, const toml::table& table) : path_(path), table_(table) {}

  std::string where(const toml::node* node) const {
    return node != nullptr ? fmt::format("{}:{}", path_, node->source().begin.line) : path_;
  }
  [[noreturn]] void fail_at(const toml::node* node, const std::string& label,
                            const std::string& problem) const {
    throw ConfigError(fmt::format("{}: sweep.{} {}", where(node), label, problem));
  }
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    fail_at(table_.get(key), key, problem);
  }
  bool has(const std::string& key) const { return table_.contains(key); }
  const toml::node& node(const std::string& key) const { return *table_.get(key); }

  std::string string(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    const auto* value = node(key).as_string();
    if (value == nullptr) fail(key, "must be a string");
    return value->get();
  }
  double number(const toml::node& n, const std::string& key) const {
    if (const auto* f = n.as_floating_point()) return f->get();
    if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
    fail(key, "must be a number");
  }
  double positive(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    const double x = number(node(key), key);
    if (!(x > 0.0) || !std::isfinite(x)) fail(key, fmt::format("= {} must be > 0", x));
    return x;
  }
  // The legacy form's `plural` = [...] or `singular_range` = {...}, exactly one.
  std::vector<double> legacy_values(const std::string& list_key, const std::string& range_key,
                                    bool zero_allowed) const {
    if (has(list_key) == has(range_key))
      fail(list_key, fmt::format("or sweep.{} is needed (exactly one of them)", range_key));
    std::vector<double> values;
    if (has(list_key)) {
      const toml::array* list = node(list_key).as_array();
      if (list == nullptr || list->empty()) fail(list_key, "must be a non-empty array of numbers");
      for (const toml::node& item : *list) values.push_back(number(item, list_key));
    } else {
      values = range(node(range_key), range_key);
    }
    for (const double x : values)
      if (!std::isfinite(x) || x < 0.0 || (x == 0.0 && !zero_allowed))
        fail(has(list_key) ? list_key : range_key,
             fmt::format("holds {}: values must be {}", x, zero_allowed ? ">= 0" : "> 0"));
    return values;
  }
  // {from, to, count, spacing = "linear" | "log"}; `key` names it in errors.
  std::vector<double> range(const toml::node& n, const std::string& key) const {
    const toml::table* r = n.as_table();
    if (r == nullptr) fail_at(&n, key, "must be a table {from = , to = , count = , spacing = }");
    for (auto&& [name, item] : *r)
      if (name.str() != "from" && name.str() != "to" && name.str() != "count" &&
          name.str() != "spacing")
        fail_at(&n, key, fmt::format("has an unknown key '{}' (from, to, count, spacing)", name.str()));
    auto field = [&](const char* name) {
      const toml::node* item = r->get(name);
      if (item == nullptr) fail_at(&n, key, fmt::format("needs '{}'", name));
      return number(*item, key + "." + name);
    };
    const double from = field("from"), to = field("to");
    const auto* count_node = r->get("count");
    const auto* count = count_node != nullptr ? count_node->as_integer() : nullptr;
    if (count == nullptr || count->get() < 2) fail_at(&n, key, "needs 'count', an integer >= 2");
    std::string spacing = "linear";
    if (const toml::node* item = r->get("spacing")) {
      if (item->as_string() == nullptr) fail_at(&n, key, "'spacing' must be \"linear\" or \"log\"");
      spacing = item->as_string()->get();
    }
    if (spacing != "linear" && spacing != "log")
      fail_at(&n, key, fmt::format("spacing = \"{}\" must be \"linear\" or \"log\"", spacing));
    if (spacing == "log" && !(from > 0.0 && to > 0.0))
      fail_at(&n, key, "with spacing = \"log\" needs from > 0 and to > 0");
    std::vector<double> values;
    const auto n_values = count->get();
    for (std::int64_t i = 0; i < n_values; ++i) {
      const double s = static_cast<double>(i) / static_cast<double>(n_values - 1);
      // The ends exactly as written: exp(log(x)) need not be x.
      values.push_back(i == 0              ? from
                       : i == n_values - 1 ? to
                       : spacing == "linear"
                           ? from + s * (to - from)
                           : std::exp(std::log(from) + s * (std::log(to) - std::log(from))));
    }
    return values;
  }
  // One key's values in grid or zip: a list of TOML values or a range.
  SweepKey key_values(const std::string& table, const std::string& name,
                      const toml::node& n) const {
    const std::string label = fmt::format("{}.\"{}\"", table, name);
    SweepKey key{name, {}};
    if (n.is_table()) {
      const bool integer = config_keys::key_kind(name) == config_keys::KeyKind::Integer;
      for (const double x : range(n, label))
        key.values.push_back(integer ? toml_value(static_cast<std::int64_t>(std::llround(x)))
                                     : toml_value(x));
      return key;
    }
    const toml::array* list = n.as_array();
    if (list == nullptr || list->empty())
      fail_at(&n, label, "must be a non-empty array of values or a range {from, to, count, spacing}");
    for (const toml::node& item : *list) {
      if (const auto* i = item.as_integer()) {
        key.values.push_back(toml_value(i->get()));
      } else if (const auto* f = item.as_floating_point()) {
        key.values.push_back(toml_value(f->get()));
      } else if (const auto* s = item.as_string()) {
        key.values.push_back(toml_value(s->get()));
      } else if (const auto* b = item.as_boolean()) {
        key.values.push_back(toml_value(b->get()));
      } else {
        fail_at(&n, label, "holds a value that is no number, string or boolean");
      }
    }
    return key;
  }
  std::vector<std::string> strings(const std::string& key) const {
    std::vector<std::string> out;
    if (!has(key)) return out;
    const toml::array* list = node(key).as_array();
    if (list == nullptr) fail(key, "must be an array of \"key=value\" strings");
    for (const toml::node& item : *list) {
      if (item.as_string() == nullptr) fail(key, "must be an array of \"key=value\" strings");
      out.push_back(item.as_string()->get());
    }
    return out;
  }
  std::vector<std::int64_t> seeds(std::int64_t fallback) const {
    if (!has("seeds")) return {fallback};
    const toml::array* list = node("seeds").as_array();
    if (list == nullptr || list->empty()) fail("seeds", "must be a non-empty array of integers");
    std::vector<std::int64_t> out;
    for (const toml::node& item : *list) {
      const auto* seed = item.as_integer();
      if (seed == nullptr || seed->get() < 0) fail("seeds", "must hold integers >= 0");
      if (std::find(out.begin(), out.end(), seed->get()) != out.end())
        fail("seeds", fmt::format("holds {} twice", seed->get()));
      out.push_back(seed->get());
    }
    return out;
  }

 private:
  const std::string& path_;
  const toml::table& table_;
};

const std::set<std::string> kLegacyKeys = {"vary",        "amplitudes",  "amplitude_range",
                                           "frequency",   "frequencies", "frequency_range"};

// The legacy form: vary = "amplitude" | "frequency" and its values.
void read_legacy(const SweepReader& reader, Sweep& sweep) {
  const std::string vary = reader.string("vary");
  const auto form = choice_named<SweepForm>(vary);
  if (!form || !is_legacy(*form))
    reader.fail("vary", fmt::format("= \"{}\" must be \"amplitude\" or \"frequency\"", vary));
  sweep.vary = *form;
  auto refuse = [&](std::initializer_list<const char*> keys) {
    for (const char* key : keys)
      if (reader.has(key)) reader.fail(key, fmt::format("does not apply to vary = \"{}\"", vary));
  };
  refuse({"grid", "zip"});
  const std::string where = reader.where(&reader.node("vary")) + ": sweep.vary";
  sweep.fixed.push_back({"vibration.enabled", "true", where});
  SweepKey key;
  std::vector<double> values;
  if (sweep.vary == SweepForm::amplitude) {
    refuse({"frequencies", "frequency_range", "strain_amplitude"});
    key.name = "vibration.amplitude";
    values = reader.legacy_values("amplitudes", "amplitude_range", true);
    sweep.fixed.push_back({"vibration.frequency", toml_value(reader.positive("frequency")),
                           reader.where(&reader.node("frequency")) + ": sweep.frequency"});
  } else {
    refuse({"amplitudes", "amplitude_range", "frequency"});
    key.name = "vibration.frequency";
    values = reader.legacy_values("frequencies", "frequency_range", false);
    sweep.strain_amplitude = reader.positive("strain_amplitude");
  }
  for (const double x : values) key.values.push_back(toml_value(x));
  sweep.keys.push_back(std::move(key));
}

// grid = {...} or zip = {...}, with an optional strain_amplitude.
void read_keys(const SweepReader& reader, Sweep& sweep) {
  sweep.vary = reader.has("grid") ? SweepForm::grid : SweepForm::zip;
  if (reader.has("grid") && reader.has("zip"))
    reader.fail("zip", "and sweep.grid cannot both be given: put every key in one of them");
  const std::string table_key(values_key(sweep.vary));
  const toml::table* table = reader.node(table_key).as_table();
  if (table == nullptr || table->empty())
    reader.fail(table_key, "must be a table of keys and their values, e.g. { \"particles.friction\" "
                            "= [0.1, 0.3] }");
  // In the file's order (a TOML table iterates in key order).
  std::vector<std::pair<toml::source_position, std::string>> names;
  for (auto&& [name, node] : *table) names.emplace_back(name.source().begin, std::string(name.str()));
  std::sort(names.begin(), names.end(), [](const auto& a, const auto& b) {
    return a.first.line != b.first.line ? a.first.line < b.first.line
                                        : a.first.column < b.first.column;
  });
  for (const auto& [position, name] : names)
    sweep.keys.push_back(reader.key_values(table_key, name, *table->get(name)));
  if (sweep.vary == SweepForm::zip)
    for (const SweepKey& key : sweep.keys)
      if (key.values.size() != sweep.keys.front().values.size())
        reader.fail("zip", fmt::format("lists of unequal length: \"{}\" has {} values, \"{}\" {}: "
                                       "zip pairs them element by element",
                                       sweep.keys.front().name, sweep.keys.front().values.size(),
                                       key.name, key.values.size()));
  if (reader.has("strain_amplitude")) {
    for (const SweepKey& key : sweep.keys)
      if (key.name == "vibration.amplitude")
        reader.fail("strain_amplitude", "sets vibration.amplitude = 2 pi f_v A_d, which the sweep "
                                        "also varies: give one of them");
    sweep.strain_amplitude = reader.positive("strain_amplitude");
  }
}

// The parameter points, as indices into each key's values: every
// combination (the last key fastest) or element by element.
std::vector<std::vector<std::size_t>> parameter_points(const Sweep& sweep) {
  std::vector<std::vector<std::size_t>> points;
  if (sweep.vary != SweepForm::grid) {
    for (std::size_t i = 0; i < sweep.keys.front().values.size(); ++i)
      points.emplace_back(sweep.keys.size(), i);
    return points;
  }
  std::vector<std::size_t> index(sweep.keys.size(), 0);
  while (true) {
    points.push_back(index);
    std::size_t k = sweep.keys.size();
    while (k > 0 && ++index[k - 1] == sweep.keys[k - 1].values.size()) index[--k] = 0;
    if (k == 0) return points;
  }
}

// Every case, its config built and validated: a case that could not run
// (a window longer than the vibration at a low frequency, say) is refused
// now, not hours into the sweep.
void number_cases(const SweepReader& reader, Sweep& sweep,
                  const std::vector<std::string>& wheres) {
  const auto points = parameter_points(sweep);
  for (const std::int64_t seed : sweep.seeds)
    for (std::size_t p = 0; p < points.size(); ++p) {
      SweepCase c;
      c.index = static_cast<int>(sweep.cases.size());
      c.seed = seed;
      c.point = static_cast<int>(p);
      for (std::size_t k = 0; k < sweep.keys.size(); ++k)
        c.values.push_back({sweep.keys[k].name, sweep.keys[k].values[points[p][k]], wheres[k]});
      Config config;
      try {
        if (sweep.strain_amplitude) {
          // A_v from the case's f_v (as 2 pi f_v A_d, the legacy form's product).
          double frequency = sweep.base.vibration.frequency;
          for (const Setting& v : c.values)
            if (v.key == "vibration.frequency") frequency = std::strtod(v.value.c_str(), nullptr);
          c.values.push_back(
              {"vibration.amplitude",
               toml_value(2.0 * std::numbers::pi * frequency * *sweep.strain_amplitude),
               reader.where(&reader.node("strain_amplitude")) + ": sweep.strain_amplitude"});
        }
        config = sweep.case_config(c);
      } catch (const ConfigError& e) {
        const std::string message = e.what();
        if (message.starts_with(sweep.path)) throw;  // names its place already
        reader.fail(std::string(values_key(sweep.vary)), fmt::format("{}: {}", c.name(), message));
      }
      // The vibration the case's B is of: a test program's last.
      const std::vector<PlannedStage> program = plan_program(config);
      const PlannedStage* vibration = last_vibration(program);
      const Config::Vibration& vibrated =
          vibration == nullptr ? config.vibration : vibration->config.vibration;
      c.amplitude = vibrated.amplitude;
      c.frequency = vibrated.frequency;
      sweep.cases.push_back(std::move(c));
    }
}

// The base config, resolved next to the sweep file, with `set` applied.
void read_base(const SweepReader& reader, Sweep& sweep) {
  const fs::path base = reader.string("base");
  sweep.base_path = (base.is_relative() ? fs::absolute(sweep.path).parent_path() / base : base)
                        .lexically_normal()
                        .string();
  sweep.overrides = reader.strings("set");
  try {
    sweep.base = load_run_config(sweep.base_path, sweep.overrides);
  } catch (const ConfigError& e) {
    reader.fail("base", fmt::format("= \"{}\": {}", base.string(), e.what()));
  }
}

// The varied keys and their values, in either form.
void read_varied(const SweepReader& reader, Sweep& sweep) {
  if (reader.has("vary")) {
    read_legacy(reader, sweep);
  } else if (reader.has("grid") || reader.has("zip")) {
    read_keys(reader, sweep);
  } else {
    for (const std::string& key : kLegacyKeys)
      if (reader.has(key)) reader.fail("vary", "is missing (\"amplitude\" or \"frequency\")");
    reader.fail("grid", "or sweep.zip is needed: the keys to vary and their values, e.g. grid = "
                        "{ \"particles.friction\" = [0.1, 0.3] }");
  }
}

// Where each varied key's values stand in the file ("file:line: sweep.grid"),
// for the messages of the cases.
std::vector<std::string> key_places(const SweepReader& reader, const Sweep& sweep) {
  const std::string table_key(values_key(sweep.vary));
  std::vector<std::string> places;
  for (const SweepKey& key : sweep.keys) {
    const toml::node* node = reader.has(table_key) ? &reader.node(table_key) : nullptr;
    if (const toml::table* keys = node != nullptr ? node->as_table() : nullptr)
      node = keys->get(key.name);
    places.push_back(fmt::format("{}: sweep.{}", reader.where(node), table_key));
  }
  return places;
}

}  // namespace

Sweep load_sweep(const std::string& path) {
  toml::table root;
  const toml::table& table = read_single_table(path, "sweep", root);
  const SweepReader reader(path, table);
  std::set<std::string> known = {"base", "set", "grid", "zip", "strain_amplitude", "seeds"};
  known.insert(kLegacyKeys.begin(), kLegacyKeys.end());
  for (auto&& [name, node] : table)
    if (!known.contains(std::string(name.str())))
      reader.fail(std::string(name.str()),
                  "is not a sweep key (base, set, grid, zip, strain_amplitude, seeds; or vary, "
                  "amplitudes, amplitude_range, frequency, frequencies, frequency_range)");

  Sweep sweep;
  sweep.path = path;
  read_base(reader, sweep);
  read_varied(reader, sweep);
  sweep.seeds = reader.seeds(sweep.base.random.seed);
  number_cases(reader, sweep, key_places(reader, sweep));
  std::vector<std::string> varied = sweep.key_names();
  if (sweep.strain_amplitude) varied.emplace_back("vibration.amplitude");
  sweep.fork_point = shared_fork_point(varied, sweep.base);
  sweep.fork_stage = shared_fork_stage(varied, sweep.base);
  return sweep;
}

std::string sweep_file_text(const Sweep& sweep) {
  std::string text = fmt::format("# written by vibrotriax from {}\n[sweep]\nbase = {}\n", sweep.path,
                                 toml_value(sweep.base_path));
  auto list = [](const std::vector<std::string>& items) {
    std::string s = "[";
    for (std::size_t k = 0; k < items.size(); ++k) s += (k == 0 ? "" : ", ") + items[k];
    return s + "]";
  };
  std::vector<std::string> quoted;
  for (const std::string& o : sweep.overrides) quoted.push_back(toml_value(o));
  if (!quoted.empty()) text += fmt::format("set = {}\n", list(quoted));
  if (is_legacy(sweep.vary)) {
    text += fmt::format("vary = \"{}\"\n{} = {}\n", name_of(sweep.vary), values_key(sweep.vary),
                        list(sweep.keys.front().values));
    for (const Setting& s : sweep.fixed)
      if (s.key == "vibration.frequency") text += fmt::format("frequency = {}\n", s.value);
  } else {
    text += fmt::format("{} = {{ ", values_key(sweep.vary));
    for (std::size_t k = 0; k < sweep.keys.size(); ++k)
      text += fmt::format("{}{} = {}", k == 0 ? "" : ", ", toml_value(sweep.keys[k].name),
                          list(sweep.keys[k].values));
    text += " }\n";
  }
  if (sweep.strain_amplitude)
    text += fmt::format("strain_amplitude = {}\n", toml_value(*sweep.strain_amplitude));
  std::vector<std::string> seeds;
  for (const std::int64_t s : sweep.seeds) seeds.push_back(std::to_string(s));
  return text + fmt::format("seeds = {}\n", list(seeds));
}

}  // namespace vt
