#include "vibrotriax/sweep_layout.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "vibrotriax/atomic_file.hpp"
#include "vibrotriax/json.hpp"
#include "vibrotriax/series_file.hpp"

namespace vt {

namespace fs = std::filesystem;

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
