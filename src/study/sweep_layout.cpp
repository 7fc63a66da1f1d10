#include "study/sweep_layout.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "checkpoint/checkpoint.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "io/series_file.hpp"
#include "setup/specimen_checks.hpp"

namespace vt {

namespace fs = std::filesystem;

std::string sweep_base_dir(const std::string& out, std::int64_t seed) {
  return (fs::path(out) / fmt::format("seed-{}", seed) / "base").string();
}

std::string sweep_case_dir(const std::string& out, int index) {
  return (fs::path(out) / fmt::format("case-{}", index)).string();
}

std::string sweep_point_a_dir(const std::string& out, std::int64_t seed, const Config& shear) {
  return (fs::path(sweep_base_dir(out, seed)).parent_path() /
          ("point-A-" + config_hash(shear).substr(0, 12)))
      .string();
}

std::string sweep_fork_state(const Sweep& sweep, const std::string& out, std::int64_t seed) {
  const std::string name = sweep.fork_checkpoint();
  if (name.empty()) return "";
  return (fs::path(sweep_base_dir(out, seed)) / "checkpoints" / (name + ".h5")).string();
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

namespace {

const char* kCaseList = "sweep-cases.csv";

std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      fields.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

// "...; name = value; ..." of the comment line.
std::string comment_field(const std::string& line, const std::string& name) {
  const auto at = line.find("; " + name + " = ");
  if (at == std::string::npos) return "";
  const auto begin = at + name.size() + 5;
  return line.substr(begin, line.find(';', begin) - begin);
}

}  // namespace

void write_case_list(const Sweep& sweep, const std::string& out) {
  // Shortest round-trip numbers: sweep-collect reads back the same bits.
  std::string text = fmt::format("# vibrotriax sweep of {}; vary = {}; fork_point = {}\ncase,seed,point",
                                 sweep.path, name_of(sweep.vary), sweep.fork_text());
  for (const SweepKey& key : sweep.keys) text += "," + csv_field(key.name);
  text += ",A_v,f_v\n";
  for (const SweepCase& c : sweep.cases) {
    text += fmt::format("{},{},{}", c.index, c.seed, c.point);
    for (std::size_t k = 0; k < sweep.keys.size(); ++k)
      text += "," + csv_field(value_text(c.values[k].value));
    text += fmt::format(",{},{}\n", c.amplitude, c.frequency);
  }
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

CaseList read_case_list(const std::string& out) {
  const std::string path = (fs::path(out) / kCaseList).string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{} is not a sweep directory: no {}", out, kCaseList));
  CaseList list;
  std::vector<std::string> header;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.starts_with("#")) {
      if (const auto vary = choice_named<SweepForm>(comment_field(line, "vary"))) list.vary = *vary;
      list.fork_point = comment_field(line, "fork_point");
      continue;
    }
    if (line.empty()) continue;
    if (header.empty()) {
      header = csv_fields(line);
      // case,seed,point,<keys>,A_v,f_v; an older list has value_index and no keys.
      if (header.size() < 5 || header[0] != "case" || header[1] != "seed" ||
          header[header.size() - 2] != "A_v" || header.back() != "f_v")
        throw std::runtime_error(fmt::format("{}:{}: not a case list header: {}", path,
                                             line_number, line));
      list.keys.assign(header.begin() + 3, header.end() - 2);
      continue;
    }
    const std::vector<std::string> fields = csv_fields(line);
    SweepCase c;
    char* end = nullptr;
    auto integer = [&](const std::string& field) {
      const long long value = std::strtoll(field.c_str(), &end, 10);
      return field.empty() || *end != '\0' ? -1 : value;
    };
    c.index = static_cast<int>(integer(fields[0]));
    c.seed = fields.size() > 1 ? integer(fields[1]) : -1;
    c.point = fields.size() > 2 ? static_cast<int>(integer(fields[2])) : -1;
    if (fields.size() != header.size() || c.index < 0 || c.seed < 0 || c.point < 0)
      throw std::runtime_error(fmt::format("{}:{}: not a case row: {}", path, line_number, line));
    for (std::size_t k = 0; k < list.keys.size(); ++k) c.values.push_back({list.keys[k], fields[3 + k], ""});
    c.amplitude = std::strtod(fields[fields.size() - 2].c_str(), nullptr);
    c.frequency = std::strtod(fields.back().c_str(), nullptr);
    list.cases.push_back(std::move(c));
  }
  return list;
}

void check_same_config(const std::string& dir, const Config& expected) {
  const std::string results = (fs::path(dir) / "results.h5").string();
  Config saved;
  try {
    saved = parse_saved_config(read_root_attribute(results, "config"), results);
  } catch (const std::exception&) {
    return;  // an unreadable or torn file is rerun, not a conflict
  }
  for (const KeyDifference& d : key_differences(saved, expected))
    throw ConfigError(fmt::format(
        "{} holds a run with {} = {}, but the sweep now asks for {}: the sweep file changed; "
        "use another --out, or delete {}",
        dir, d.key, d.before, d.after, dir));
}

bool run_completed(const std::string& dir) {
  const std::string summary = (fs::path(dir) / "summary.json").string();
  if (!fs::exists(summary) || !fs::exists(fs::path(dir) / "results.h5")) return false;
  try {
    return string_or_empty(read_json_file(summary), "status") == "completed";
  } catch (const JsonError&) {
    return false;
  }
}

FileLock::FileLock(const std::string& path) : path_(path) {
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

FileLock::~FileLock() { ::close(fd_); }

}  // namespace vt
