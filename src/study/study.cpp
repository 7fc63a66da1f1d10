#include "study/study.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "io/atomic_file.hpp"
#include "study/single_table.hpp"
#include "study/sweep_layout.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

class StudyReader {
 public:
  StudyReader(const std::string& path, const toml::table& table) : path_(path), table_(table) {}

  [[noreturn]] void fail(const toml::node* node, const std::string& key,
                         const std::string& problem) const {
    const std::string where =
        node != nullptr ? fmt::format("{}:{}", path_, node->source().begin.line) : path_;
    throw ConfigError(fmt::format("{}: study.{} {}", where, key, problem));
  }
  const toml::node* get(const std::string& key) const { return table_.get(key); }

  std::string string(const toml::table& t, const std::string& key, const std::string& label,
                     bool required) const {
    const toml::node* node = t.get(key);
    if (node == nullptr) {
      if (required) fail(&t, label, "is missing");
      return "";
    }
    if (node->as_string() == nullptr) fail(node, label, "must be a string");
    return node->as_string()->get();
  }
  std::vector<std::int64_t> seeds() const {
    std::vector<std::int64_t> out;
    const toml::node* node = get("seeds");
    if (node == nullptr) return out;
    const toml::array* list = node->as_array();
    if (list == nullptr || list->empty()) fail(node, "seeds", "must be a non-empty array of integers");
    for (const toml::node& item : *list) {
      const auto* seed = item.as_integer();
      if (seed == nullptr || seed->get() < 0) fail(node, "seeds", "must hold integers >= 0");
      if (std::find(out.begin(), out.end(), seed->get()) != out.end())
        fail(node, "seeds", fmt::format("holds {} twice", seed->get()));
      out.push_back(seed->get());
    }
    return out;
  }
  std::vector<std::string> strings(const std::string& key) const {
    std::vector<std::string> out;
    const toml::node* node = get(key);
    if (node == nullptr) return out;
    const toml::array* list = node->as_array();
    if (list == nullptr) fail(node, key, "must be an array of \"key=value\" strings");
    for (const toml::node& item : *list) {
      if (item.as_string() == nullptr) fail(node, key, "must be an array of \"key=value\" strings");
      out.push_back(item.as_string()->get());
    }
    return out;
  }

 private:
  const std::string& path_;
  const toml::table& table_;
};

// The sweep as the study runs it: its seeds replaced, the study's
// overrides after its own.
Sweep with_study_settings(const Study& study, const Sweep& sweep, const std::string& file) {
  Sweep s = sweep;
  if (!study.seeds.empty()) s.seeds = study.seeds;
  s.overrides.insert(s.overrides.end(), study.overrides.begin(), study.overrides.end());
  write_file_atomically(file, sweep_file_text(s));
  return load_sweep(file);
}

// One entry of `sweeps`: { name = , file = , title = }, its sweep loaded.
StudySweep read_study_sweep(const StudyReader& reader, const toml::node& item, const Study& study) {
  const toml::table* entry = item.as_table();
  if (entry == nullptr) reader.fail(&item, "sweeps", "must hold tables { name = , file = , title = }");
  for (auto&& [name, node] : *entry)
    if (name.str() != "name" && name.str() != "file" && name.str() != "title")
      reader.fail(&node, "sweeps",
                  fmt::format("has an unknown key '{}' (name, file, title)", name.str()));
  StudySweep s;
  s.name = reader.string(*entry, "name", "sweeps.name", true);
  if (s.name.empty() || s.name.find_first_of("/\\. ") != std::string::npos)
    reader.fail(entry->get("name"), "sweeps.name",
                fmt::format("= \"{}\" must be a plain directory name", s.name));
  for (const StudySweep& other : study.sweeps)
    if (other.name == s.name)
      reader.fail(entry->get("name"), "sweeps.name", fmt::format("\"{}\" is given twice", s.name));
  s.title = reader.string(*entry, "title", "sweeps.title", false);
  const fs::path file = reader.string(*entry, "file", "sweeps.file", true);
  s.source = (file.is_relative() ? fs::absolute(study.path).parent_path() / file : file)
                 .lexically_normal()
                 .string();
  try {
    s.sweep = load_sweep(s.source);
  } catch (const ConfigError& e) {
    reader.fail(entry->get("file"), "sweeps.file",
                fmt::format("= \"{}\": {}", file.string(), e.what()));
  }
  return s;
}

}  // namespace

Study load_study(const std::string& path) {
  toml::table root;
  const toml::table& table = read_single_table(path, "study", root);
  const StudyReader reader(path, table);
  const std::set<std::string> known = {"title", "seeds", "set", "reference", "sweeps"};
  for (auto&& [name, node] : table)
    if (!known.contains(std::string(name.str())))
      reader.fail(&node, std::string(name.str()),
                  "is not a study key (title, seeds, set, reference, sweeps)");

  Study study;
  study.path = path;
  study.title = reader.string(table, "title", "title", false);
  if (study.title.empty()) study.title = "vibrotriax study";
  study.seeds = reader.seeds();
  study.overrides = reader.strings("set");
  study.reference = reader.string(table, "reference", "reference", false);
  const toml::node* sweeps = reader.get("sweeps");
  const toml::array* list = sweeps != nullptr ? sweeps->as_array() : nullptr;
  if (list == nullptr || list->empty())
    reader.fail(sweeps, "sweeps", "must be a non-empty array of { name = , file = , title = }");
  for (const toml::node& item : *list) study.sweeps.push_back(read_study_sweep(reader, item, study));
  if (!study.reference.empty() &&
      std::none_of(study.sweeps.begin(), study.sweeps.end(),
                   [&](const StudySweep& s) { return s.name == study.reference; }))
    reader.fail(reader.get("reference"), "reference",
                fmt::format("= \"{}\" names no sweep of the study", study.reference));
  return study;
}

void prepare_study(Study& study, const std::string& out) {
  for (std::size_t k = 0; k < study.sweeps.size(); ++k) {
    StudySweep& s = study.sweeps[k];
    const fs::path dir = fs::path(out) / s.name;
    fs::create_directories(dir);
    try {
      s.sweep = with_study_settings(study, s.sweep, (dir / "sweep.toml").string());
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("{}: sweep \"{}\" with the study's seeds and set: {}",
                                    study.path, s.name, e.what()));
    }
    // A seed's base that an earlier sweep makes too: one run, linked.
    if (s.sweep.fork_point == ProtocolPoint::Start) continue;
    for (const std::int64_t seed : s.sweep.seeds)
      for (std::size_t j = 0; j < k; ++j) {
        const Sweep& earlier = study.sweeps[j].sweep;
        if (earlier.fork_point != s.sweep.fork_point || earlier.fork_stage != s.sweep.fork_stage ||
            std::find(earlier.seeds.begin(), earlier.seeds.end(), seed) == earlier.seeds.end() ||
            !(earlier.base_config(seed) == s.sweep.base_config(seed)))
          continue;
        const fs::path link = dir / fmt::format("seed-{}", seed);
        if (!fs::exists(fs::symlink_status(link)))
          fs::create_directory_symlink(fs::path("..") / study.sweeps[j].name / link.filename(),
                                       link);
        break;
      }
  }
}

ReferencePair reference_pair(const Study& study) {
  const auto it = std::find_if(study.sweeps.begin(), study.sweeps.end(),
                               [&](const StudySweep& s) { return s.name == study.reference; });
  if (it == study.sweeps.end()) return {};
  const Sweep& sweep = it->sweep;
  ReferencePair pair;
  if (sweep.fork_point == ProtocolPoint::PointA)
    pair.novib = fmt::format("{}/seed-{}/base", it->name, sweep.seeds.front());
  // The case whose config is the base's with its vibration.
  Config vibrated = sweep.base_config(sweep.seeds.front());
  vibrated.vibration.enabled = true;
  for (const SweepCase& c : sweep.cases)
    if (c.seed == sweep.seeds.front() && sweep.case_config(c) == vibrated)
      pair.vibrated = fmt::format("{}/case-{}", it->name, c.index);
  return pair;
}

}  // namespace vt
