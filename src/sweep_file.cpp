// Reading a sweep file: [sweep] with base, set, vary and its values, seeds.
// Every error names its key (and the line) and is found before anything runs.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "vibrotriax/sweep.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

class SweepReader {
 public:
  SweepReader(const std::string& path, const toml::table& table) : path_(path), table_(table) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    const toml::node* node = table_.get(key);
    const std::string where =
        node != nullptr ? fmt::format("{}:{}", path_, node->source().begin.line) : path_;
    throw ConfigError(fmt::format("{}: sweep.{} {}", where, key, problem));
  }
  bool has(const std::string& key) const { return table_.contains(key); }

  std::string string(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    const auto* value = table_.get(key)->as_string();
    if (value == nullptr) fail(key, "must be a string");
    return value->get();
  }
  double number(const toml::node& node, const std::string& key) const {
    if (const auto* f = node.as_floating_point()) return f->get();
    if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
    fail(key, "must be a number");
  }
  double positive(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    const double x = number(*table_.get(key), key);
    if (!(x > 0.0) || !std::isfinite(x)) fail(key, fmt::format("= {} must be > 0", x));
    return x;
  }
  // `plural` = [...] or `singular_range` = {from, to, count, spacing}, exactly one.
  std::vector<double> values(const std::string& list_key, const std::string& range_key,
                             bool zero_allowed) const {
    if (has(list_key) == has(range_key))
      fail(list_key, fmt::format("or sweep.{} is needed (exactly one of them)", range_key));
    std::vector<double> values;
    if (has(list_key)) {
      const toml::array* list = table_.get(list_key)->as_array();
      if (list == nullptr || list->empty()) fail(list_key, "must be a non-empty array of numbers");
      for (const toml::node& item : *list) values.push_back(number(item, list_key));
    } else {
      values = range(range_key);
    }
    for (const double x : values)
      if (!std::isfinite(x) || x < 0.0 || (x == 0.0 && !zero_allowed))
        fail(has(list_key) ? list_key : range_key,
             fmt::format("holds {}: values must be {}", x, zero_allowed ? ">= 0" : "> 0"));
    return values;
  }
  std::vector<double> range(const std::string& key) const {
    const toml::table* r = table_.get(key)->as_table();
    if (r == nullptr) fail(key, "must be a table {from = , to = , count = , spacing = }");
    for (auto&& [name, node] : *r)
      if (name.str() != "from" && name.str() != "to" && name.str() != "count" &&
          name.str() != "spacing")
        fail(key, fmt::format("has an unknown key '{}' (from, to, count, spacing)", name.str()));
    auto field = [&](const char* name) {
      const toml::node* node = r->get(name);
      if (node == nullptr) fail(key, fmt::format("needs '{}'", name));
      return number(*node, key + "." + name);
    };
    const double from = field("from"), to = field("to");
    const auto* count_node = r->get("count");
    const auto* count = count_node != nullptr ? count_node->as_integer() : nullptr;
    if (count == nullptr || count->get() < 2) fail(key, "needs 'count', an integer >= 2");
    std::string spacing = "linear";
    if (const toml::node* node = r->get("spacing")) {
      if (node->as_string() == nullptr) fail(key, "'spacing' must be \"linear\" or \"log\"");
      spacing = node->as_string()->get();
    }
    if (spacing != "linear" && spacing != "log")
      fail(key, fmt::format("spacing = \"{}\" must be \"linear\" or \"log\"", spacing));
    if (spacing == "log" && !(from > 0.0 && to > 0.0))
      fail(key, "with spacing = \"log\" needs from > 0 and to > 0");
    std::vector<double> values;
    const auto n = count->get();
    for (std::int64_t i = 0; i < n; ++i) {
      const double s = static_cast<double>(i) / static_cast<double>(n - 1);
      // The ends exactly as written: exp(log(x)) need not be x.
      values.push_back(i == 0       ? from
                       : i == n - 1 ? to
                       : spacing == "linear"
                           ? from + s * (to - from)
                           : std::exp(std::log(from) + s * (std::log(to) - std::log(from))));
    }
    return values;
  }
  std::vector<std::string> strings(const std::string& key) const {
    std::vector<std::string> out;
    if (!has(key)) return out;
    const toml::array* list = table_.get(key)->as_array();
    if (list == nullptr) fail(key, "must be an array of \"key=value\" strings");
    for (const toml::node& item : *list) {
      if (item.as_string() == nullptr) fail(key, "must be an array of \"key=value\" strings");
      out.push_back(item.as_string()->get());
    }
    return out;
  }
  std::vector<std::int64_t> seeds(std::int64_t fallback) const {
    if (!has("seeds")) return {fallback};
    const toml::array* list = table_.get("seeds")->as_array();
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

}  // namespace

Sweep load_sweep(const std::string& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error))
    throw ConfigError(fmt::format("cannot read sweep file '{}'", path));
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const std::string what = e.description().empty() ? "cannot read" : std::string(e.description());
    throw ConfigError(fmt::format("{}:{}: {}", path, e.source().begin.line, what));
  }
  for (auto&& [name, node] : root)
    if (name.str() != "sweep")
      throw ConfigError(fmt::format("{}:{}: unknown table '{}': a sweep file has only [sweep]",
                                    path, name.source().begin.line, name.str()));
  const toml::table* table = root["sweep"].as_table();
  if (table == nullptr) throw ConfigError(path + ": the table [sweep] is missing");
  const SweepReader reader(path, *table);

  const std::set<std::string> known = {"base", "set",       "vary",             "amplitudes",
                                       "amplitude_range",   "frequency",        "frequencies",
                                       "frequency_range",   "strain_amplitude", "seeds"};
  for (auto&& [name, node] : *table)
    if (!known.contains(std::string(name.str())))
      reader.fail(std::string(name.str()),
                  "is not a sweep key (base, set, vary, amplitudes, amplitude_range, frequency, "
                  "frequencies, frequency_range, strain_amplitude, seeds)");

  Sweep sweep;
  sweep.path = path;
  const fs::path base = reader.string("base");
  sweep.base_path = (base.is_relative() ? fs::absolute(path).parent_path() / base : base)
                        .lexically_normal()
                        .string();
  sweep.overrides = reader.strings("set");
  try {
    sweep.base = load_config(sweep.base_path, sweep.overrides);
  } catch (const ConfigError& e) {
    reader.fail("base", fmt::format("= \"{}\": {}", base.string(), e.what()));
  }

  const std::string vary = reader.string("vary");
  auto refuse = [&](std::initializer_list<const char*> keys) {
    for (const char* key : keys)
      if (reader.has(key)) reader.fail(key, fmt::format("does not apply to vary = \"{}\"", vary));
  };
  if (vary == "amplitude") {
    sweep.vary = SweepVariable::Amplitude;
    refuse({"frequencies", "frequency_range", "strain_amplitude"});
    sweep.values = reader.values("amplitudes", "amplitude_range", true);
    sweep.frequency = reader.positive("frequency");
  } else if (vary == "frequency") {
    sweep.vary = SweepVariable::Frequency;
    refuse({"amplitudes", "amplitude_range", "frequency"});
    sweep.values = reader.values("frequencies", "frequency_range", false);
    sweep.strain_amplitude = reader.positive("strain_amplitude");
  } else {
    reader.fail("vary", fmt::format("= \"{}\" must be \"amplitude\" or \"frequency\"", vary));
  }
  sweep.seeds = reader.seeds(sweep.base.random.seed);

  // Refuse a case that could not run (a window longer than the vibration at
  // a low frequency, say) now, not hours into the sweep.
  for (const SweepCase& c : sweep.cases()) {
    try {
      validate(sweep.case_config(c));
    } catch (const ConfigError& e) {
      reader.fail(sweep.vary == SweepVariable::Amplitude ? "amplitudes" : "frequencies",
                  fmt::format("case {} (A_v = {} 1/s, f_v = {} Hz): {}", c.index, c.amplitude,
                              c.frequency, e.what()));
    }
  }
  return sweep;
}

}  // namespace vt
