#include "vibrotriax/sweep.hpp"

#include <fmt/format.h>
#include <sys/file.h>
#include <toml++/toml.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>
#include <thread>

#include "hdf5_archive.hpp"
#include "vibrotriax/checkpoint_store.hpp"
#include "vibrotriax/json_reader.hpp"
#include "vibrotriax/json_writer.hpp"
#include "vibrotriax/series_file.hpp"
#include "vibrotriax/stop_signal.hpp"

namespace vt {

namespace fs = std::filesystem;

const char* sweep_variable_name(SweepVariable variable) {
  return variable == SweepVariable::Amplitude ? "amplitude" : "frequency";
}

double SweepCase::strain_amplitude() const {
  return amplitude / (2.0 * std::numbers::pi * frequency);
}

double SweepCase::acceleration_amplitude() const {
  return amplitude * 2.0 * std::numbers::pi * frequency;
}

std::string SweepCase::name() const {
  return fmt::format("case {} (seed {}, A_v = {:.4g} 1/s, f_v = {:.4g} Hz)", index, seed,
                     amplitude, frequency);
}

std::vector<SweepCase> Sweep::cases() const {
  std::vector<SweepCase> list;
  for (const std::int64_t seed : seeds)
    for (std::size_t v = 0; v < values.size(); ++v) {
      SweepCase c;
      c.index = static_cast<int>(list.size());
      c.seed = seed;
      c.value_index = static_cast<int>(v);
      if (vary == SweepVariable::Amplitude) {
        c.amplitude = values[v];
        c.frequency = frequency;
      } else {
        c.frequency = values[v];
        c.amplitude = 2.0 * std::numbers::pi * values[v] * strain_amplitude;
      }
      list.push_back(c);
    }
  return list;
}

Config Sweep::base_config(std::int64_t seed) const {
  Config c = base;
  c.random.seed = seed;
  c.vibration.enabled = false;
  return c;
}

Config Sweep::case_config(const SweepCase& sc) const {
  Config c = base;
  c.random.seed = sc.seed;
  c.vibration.enabled = true;
  c.vibration.amplitude = sc.amplitude;
  c.vibration.frequency = sc.frequency;
  return c;
}

// ---------------------------------------------------------------------------
// Reading the sweep file.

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

// ---------------------------------------------------------------------------
// The directory layout.

std::string sweep_base_dir(const std::string& out, std::int64_t seed) {
  return (fs::path(out) / fmt::format("seed-{}", seed) / "base").string();
}

std::string sweep_point_a(const std::string& out, std::int64_t seed) {
  return (fs::path(sweep_base_dir(out, seed)) / "checkpoints" / "point-A.h5").string();
}

std::string sweep_case_dir(const std::string& out, int index) {
  return (fs::path(out) / fmt::format("case-{}", index)).string();
}

namespace {

const char* kCaseList = "sweep-cases.csv";
const char* kCaseListHeader = "case,seed,value_index,A_v,f_v";

}  // namespace

void write_case_list(const Sweep& sweep, const std::string& out) {
  // Shortest round-trip numbers: sweep-collect reads back the same bits.
  std::string text = fmt::format("# vibrotriax sweep of {}; vary = {}\n{}\n", sweep.path,
                                 sweep_variable_name(sweep.vary), kCaseListHeader);
  for (const SweepCase& c : sweep.cases())
    text += fmt::format("{},{},{},{},{}\n", c.index, c.seed, c.value_index, c.amplitude,
                        c.frequency);
  fs::create_directories(out);
  // Every task of a job array writes the same list at once: each through a
  // file of its own, renamed into place, so that no two share a temporary.
  const std::string path = (fs::path(out) / kCaseList).string();
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);  // tasks on two nodes may share a pid
  const std::string own = fmt::format("{}.{}.{}", path, host, ::getpid());
  write_file_atomically(own, text);
  fs::rename(own, path);
}

namespace {

struct CaseList {
  SweepVariable vary = SweepVariable::Amplitude;
  std::vector<SweepCase> cases;
};

CaseList read_case_list(const std::string& out) {
  const std::string path = (fs::path(out) / kCaseList).string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{} is not a sweep directory: no {}", out, kCaseList));
  CaseList list;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.starts_with("#")) {
      if (line.find("vary = frequency") != std::string::npos) list.vary = SweepVariable::Frequency;
      continue;
    }
    if (line.empty() || line == kCaseListHeader) continue;
    SweepCase c;
    char comma[4] = {};
    std::istringstream fields(line);
    fields >> c.index >> comma[0] >> c.seed >> comma[1] >> c.value_index >> comma[2];
    std::string numbers;
    std::getline(fields, numbers);
    const auto split = numbers.find(',');
    if (!fields.eof() || split == std::string::npos || comma[0] != ',' || comma[1] != ',' ||
        comma[2] != ',')
      throw std::runtime_error(fmt::format("{}:{}: not a case row: {}", path, line_number, line));
    c.amplitude = std::strtod(numbers.substr(0, split).c_str(), nullptr);
    c.frequency = std::strtod(numbers.substr(split + 1).c_str(), nullptr);
    list.cases.push_back(c);
  }
  return list;
}

// A run directory's config, as stored in its results.h5, must be `expected`:
// a sweep file changed under an existing DIR must not mix two sweeps.
void check_same_config(const std::string& dir, const Config& expected) {
  const std::string results = (fs::path(dir) / "results.h5").string();
  Config saved;
  try {
    saved = parse_saved_config(read_root_attribute(results, "config"), results);
  } catch (const std::exception&) {
    return;  // an unreadable or torn file is rerun, not a conflict
  }
  const auto before = key_values(saved), after = key_values(expected);
  for (std::size_t k = 0; k < before.size(); ++k)
    if (before[k].second != after[k].second)
      throw ConfigError(fmt::format(
          "{} holds a run with {} = {}, but the sweep now asks for {}: the sweep file changed; "
          "use another --out, or delete {}",
          dir, before[k].first, before[k].second, after[k].second, dir));
}

bool run_completed(const std::string& dir) {
  const std::string summary = (fs::path(dir) / "summary.json").string();
  if (!fs::exists(summary) || !fs::exists(fs::path(dir) / "results.h5")) return false;
  try {
    return read_json_file(summary).string_or_empty("status") == "completed";
  } catch (const JsonError&) {
    return false;
  }
}

// Continues the run in `dir` from its newest valid checkpoint when it holds
// one of `config` (a run stopped by a signal or killed); anything else
// starts afresh in a cleaned directory.
RunSummary resume_or_start(const std::string& dir, const Config& config, RunOptions options,
                           const std::function<RunSummary(const RunOptions&)>& start) {
  options.out_dir = dir;
  if (fs::exists(fs::path(dir) / "results.h5") && fs::exists(fs::path(dir) / "checkpoints")) {
    try {
      std::vector<std::string> skipped;
      Checkpoint checkpoint = read_checkpoint(CheckpointStore::newest_valid(dir, skipped));
      if (checkpoint.config == config) return resume_experiment(std::move(checkpoint), options);
    } catch (const CheckpointError&) {
      // nothing valid to continue from
    }
  }
  for (const char* name : {"results.h5", "summary.json", "checkpoints", "snapshots.h5",
                           "snapshots.xdmf"})
    fs::remove_all(fs::path(dir) / name);
  fs::create_directories(dir);
  return start(options);
}

// An exclusive flock on a file; released by the kernel when the holder
// exits, however it exits, so a killed task never leaves a stale lock.
class FileLock {
 public:
  // Acquired, or not (another process holds it). Throws when the file
  // system does not support locks.
  explicit FileLock(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw std::runtime_error(fmt::format("cannot open the lock {}: {}", path, std::strerror(errno)));
    if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
      held_ = true;
    } else if (errno != EWOULDBLOCK) {
      const int error = errno;
      ::close(fd_);
      throw std::runtime_error(fmt::format(
          "cannot lock {}: {}; on a file system without locks, make each seed's base first "
          "(run one case of each seed alone)",
          path, std::strerror(error)));
    }
  }
  ~FileLock() { ::close(fd_); }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  bool held() const { return held_; }

 private:
  std::string path_;
  int fd_ = -1;
  bool held_ = false;
};

}  // namespace

std::string ensure_point_a(const Sweep& sweep, const std::string& out, std::int64_t seed,
                           const RunOptions& options, double timeout, std::FILE* log) {
  const std::string base_dir = sweep_base_dir(out, seed);
  std::string point_a = sweep_point_a(out, seed);
  const Config config = sweep.base_config(seed);
  fs::create_directories(base_dir);
  const std::string lock_path = (fs::path(base_dir).parent_path() / "base.lock").string();
  const auto start = std::chrono::steady_clock::now();
  bool said_waiting = false;
  while (true) {
    if (run_completed(base_dir)) {
      check_same_config(base_dir, config);
      return point_a;
    }
    const bool have_point_a = fs::exists(point_a);
    const FileLock lock(lock_path);
    if (lock.held()) {
      // Ours to make (or, after a crash, to resume or finish: the shear
      // past A is the reference curve without vibration).
      check_same_config(base_dir, config);
      if (log != nullptr)
        fmt::print(log, "seed {}: {} the base run in {} (phases 1-2, then shear past A)\n", seed,
                   have_point_a ? "finishing" : "making", base_dir);
      resume_or_start(base_dir, config, options,
                      [&](const RunOptions& o) { return run_experiment(config, o); });
      return point_a;
    }
    // Another task holds the lock and is making the base, or finishing its
    // tail after point A, which this case does not need.
    if (have_point_a) return point_a;
    if (const int sig = stop_signal(); sig != 0)
      throw std::runtime_error(fmt::format("stopped by signal {} while waiting for {}", sig, point_a));
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (waited > timeout)
      throw std::runtime_error(fmt::format(
          "waited {:.0f} s for {}, which another task is making (it holds {}); raise "
          "--base-timeout",
          waited, point_a, lock_path));
    if (!said_waiting && log != nullptr)
      fmt::print(log, "seed {}: waiting for another task to make {}\n", seed, point_a);
    said_waiting = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

bool case_completed(const Sweep& sweep, const std::string& out, const SweepCase& c) {
  const std::string dir = sweep_case_dir(out, c.index);
  if (!run_completed(dir)) return false;
  check_same_config(dir, sweep.case_config(c));
  return true;
}

RunSummary run_case(const Sweep& sweep, const std::string& out, const SweepCase& c,
                    const RunOptions& options, double base_timeout, std::FILE* log) {
  const Config config = sweep.case_config(c);
  const std::string dir = sweep_case_dir(out, c.index);
  check_same_config(dir, config);
  const std::string point_a = ensure_point_a(sweep, out, c.seed, options, base_timeout, log);
  return resume_or_start(dir, config, options, [&](const RunOptions& o) {
    return fork_experiment(read_checkpoint(point_a), config, o);
  });
}

// ---------------------------------------------------------------------------
// Collecting the results.

namespace {

struct TableColumn {
  std::string name, unit, description;
  std::vector<double> values;
  bool integer = false;
};

// The same columns as a CSV table and as a group of 1-D datasets.
std::string to_csv(const std::vector<TableColumn>& columns) {
  std::string text;
  for (std::size_t k = 0; k < columns.size(); ++k)
    text += (k == 0 ? "" : ",") + columns[k].name;
  text += "\n";
  const std::size_t rows = columns.empty() ? 0 : columns[0].values.size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const double x = columns[k].values[r];
      text += k == 0 ? "" : ",";
      text += columns[k].integer ? fmt::format("{}", std::llround(x)) : fmt::format("{}", x);
    }
    text += "\n";
  }
  return text;
}

void write_group(const h5::Group& file, const std::string& name,
                 const std::vector<TableColumn>& columns) {
  const auto group = file.create_group(name);
  for (const TableColumn& column : columns) {
    const h5::Meta meta{column.unit, column.description};
    if (column.integer) {
      const std::vector<std::int64_t> values(column.values.begin(), column.values.end());
      group.write(column.name, values, &meta);
    } else {
      group.write(column.name, column.values, &meta);
    }
  }
}

// The results of every quantity, with the accessor that reads it from a row.
struct Quantity {
  const char* name;
  const char* unit;
  const char* description;
  double SweepRow::*field;
};

const std::vector<Quantity>& quantities() {
  static const std::vector<Quantity> list = {
      {"phi_A_deg", "deg", "friction angle at point A", &SweepRow::phi_a_deg},
      {"phi_B_deg", "deg", "friction angle at point B (windowed mean)", &SweepRow::phi_b_deg},
      {"delta_phi_deg", "deg", "phi_B - phi_A", &SweepRow::delta_phi_deg},
      {"eps_v_A", "1", "volumetric strain at point A", &SweepRow::eps_v_a},
      {"eps_v_B", "1", "volumetric strain at point B", &SweepRow::eps_v_b},
      {"delta_eps_v", "1", "eps_v_B - eps_v_A", &SweepRow::delta_eps_v},
  };
  return list;
}

// The vibration parameters of a list of cases.
std::vector<TableColumn> parameter_columns(const std::vector<SweepCase>& cases) {
  std::vector<TableColumn> columns = {
      {"A_v", "1/s", "axial strain-rate amplitude", {}, false},
      {"f_v", "Hz", "vibration frequency", {}, false},
      {"A_d", "1", "strain amplitude A_v / (2 pi f_v)", {}, false},
      {"A_a", "1/s^2", "acceleration amplitude A_v 2 pi f_v", {}, false},
  };
  for (const SweepCase& c : cases) {
    columns[0].values.push_back(c.amplitude);
    columns[1].values.push_back(c.frequency);
    columns[2].values.push_back(c.strain_amplitude());
    columns[3].values.push_back(c.acceleration_amplitude());
  }
  return columns;
}

std::vector<TableColumn> case_table(const std::vector<SweepRow>& rows) {
  std::vector<SweepCase> cases;
  TableColumn index{"case", "1", "case index (DIR/case-<k>)", {}, true};
  TableColumn seed{"seed", "1", "random.seed of the packing", {}, true};
  for (const SweepRow& row : rows) {
    cases.push_back(row.c);
    index.values.push_back(row.c.index);
    seed.values.push_back(static_cast<double>(row.c.seed));
  }
  std::vector<TableColumn> columns = {index, seed};
  for (TableColumn& column : parameter_columns(cases)) columns.push_back(std::move(column));
  for (const Quantity& q : quantities()) {
    TableColumn column{q.name, q.unit, q.description, {}, false};
    for (const SweepRow& row : rows) column.values.push_back(row.*q.field);
    columns.push_back(std::move(column));
  }
  TableColumn wall{"wall_seconds", "s", "wall-clock time of the case's vibration stage", {}, false};
  for (const SweepRow& row : rows) wall.values.push_back(row.wall_seconds);
  columns.push_back(std::move(wall));
  return columns;
}

// Mean and sample standard deviation over the seeds, per parameter value.
std::vector<TableColumn> stats_table(const std::vector<SweepRow>& rows) {
  std::vector<std::vector<const SweepRow*>> groups;
  std::vector<int> value_of_group;
  for (const SweepRow& row : rows) {
    auto it = std::find(value_of_group.begin(), value_of_group.end(), row.c.value_index);
    if (it == value_of_group.end()) {
      value_of_group.push_back(row.c.value_index);
      groups.emplace_back();
      it = value_of_group.end() - 1;
    }
    groups[static_cast<std::size_t>(it - value_of_group.begin())].push_back(&row);
  }
  std::vector<SweepCase> first_of_group;
  TableColumn seeds{"seeds", "1", "number of seeds averaged", {}, true};
  for (const auto& group : groups) {
    first_of_group.push_back(group.front()->c);
    seeds.values.push_back(static_cast<double>(group.size()));
  }
  std::vector<TableColumn> columns = parameter_columns(first_of_group);
  columns.push_back(seeds);
  for (const Quantity& q : quantities()) {
    TableColumn mean{std::string(q.name) + "_mean", q.unit,
                     std::string("mean over the seeds of ") + q.description, {}, false};
    TableColumn std_dev{std::string(q.name) + "_std", q.unit,
                        std::string("sample standard deviation over the seeds of ") +
                            q.description,
                        {}, false};
    for (const auto& group : groups) {
      double sum = 0.0;
      for (const SweepRow* row : group) sum += row->*q.field;
      const double m = sum / static_cast<double>(group.size());
      double squares = 0.0;
      for (const SweepRow* row : group) squares += (row->*q.field - m) * (row->*q.field - m);
      mean.values.push_back(m);
      std_dev.values.push_back(group.size() > 1
                                   ? std::sqrt(squares / static_cast<double>(group.size() - 1))
                                   : NAN);
    }
    columns.push_back(std::move(mean));
    columns.push_back(std::move(std_dev));
  }
  return columns;
}

void write_sweep_h5(const std::string& path, SweepVariable vary,
                    const std::vector<TableColumn>& cases, const std::vector<TableColumn>* stats) {
  // Written beside and renamed, so a reader never sees a half-written file.
  const std::string temporary = path + ".tmp";
  {
    h5::File file = h5::File::create(temporary, {.unsieved = false});
    file.set_attribute("vary", std::string(sweep_variable_name(vary)));
    write_group(file, "cases", cases);
    if (stats != nullptr) write_group(file, "stats", *stats);
    file.close();
  }
  fs::rename(temporary, path);
}

}  // namespace

SweepCollection collect_sweep(const std::string& out) {
  const CaseList list = read_case_list(out);
  SweepCollection collection;
  collection.cases = static_cast<int>(list.cases.size());
  std::set<std::int64_t> seeds;
  for (const SweepCase& c : list.cases) {
    seeds.insert(c.seed);
    const std::string summary_path = (fs::path(sweep_case_dir(out, c.index)) / "summary.json").string();
    if (!fs::exists(summary_path)) {
      collection.missing.push_back(c.name() + ": not run (no summary.json)");
      continue;
    }
    try {
      const JsonValue summary = read_json_file(summary_path);
      const std::string status = summary.string_or_empty("status");
      if (status != "completed") {
        const std::string error = summary.string_or_empty("error");
        collection.missing.push_back(fmt::format("{}: {}{}", c.name(),
                                                 status.empty() ? "no status" : status,
                                                 error.empty() ? "" : ": " + error));
        continue;
      }
      SweepRow row;
      row.c = c;
      row.phi_a_deg = summary.number_at({"phi_A_deg"});
      row.phi_b_deg = summary.number_at({"phi_B_deg"});
      row.delta_phi_deg = summary.number_at({"delta_phi_deg"});
      row.eps_v_a = summary.number_at({"eps_v_A"});
      row.eps_v_b = summary.number_at({"eps_v_B"});
      row.delta_eps_v = summary.number_at({"delta_eps_v"});
      row.wall_seconds = summary.number_at({"stages", "vibration", "wall_seconds"});
      collection.rows.push_back(row);
    } catch (const JsonError& e) {
      collection.missing.push_back(fmt::format("{}: unreadable summary: {}", c.name(),
                                               e.what()));
    }
  }
  const std::vector<TableColumn> cases = case_table(collection.rows);
  write_file_atomically((fs::path(out) / "sweep.csv").string(), to_csv(cases));
  if (seeds.size() > 1) {
    const std::vector<TableColumn> stats = stats_table(collection.rows);
    write_file_atomically((fs::path(out) / "sweep_stats.csv").string(), to_csv(stats));
    write_sweep_h5((fs::path(out) / "sweep.h5").string(), list.vary, cases, &stats);
  } else {
    write_sweep_h5((fs::path(out) / "sweep.h5").string(), list.vary, cases, nullptr);
  }
  return collection;
}

}  // namespace vt
