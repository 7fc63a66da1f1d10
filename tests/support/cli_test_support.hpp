// Helpers shared by the end-to-end tests of the command line (test_cli.cpp,
// test_checkpoint_cli.cpp): scratch directories, running the real
// `vibrotriax` binary with stdout and stderr captured to files (blocking, or
// in the background with a bounded wait), a small JSON reader of our own and
// the `series` of results.h5 read with the HDF5 C library, so that the
// outputs are checked without the project's own readers.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "files.hpp"
#include "python.hpp"

extern char** environ;

namespace vt_cli_test {

using vt_test::read_file;
using vt_test::ScratchDir;
using vt_test::shell_quote;
using vt_test::write_file;

namespace fs = std::filesystem;

inline const std::string kCli = VT_CLI_PATH;
inline const std::string kSmallConfig = std::string(VT_SOURCE_DIR) + "/configs/small.toml";

// ---------------------------------------------------------------------------
// Small text helpers.

inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

inline bool has_results(const fs::path& dir) {
  return fs::exists(dir / "results.h5") || fs::exists(dir / "summary.json");
}

// ---------------------------------------------------------------------------
// Running the binary.

struct CliResult {
  int code = -1;          // exit status, or -1 when the process did not exit normally
  int signal = 0;         // the signal that ended it, if one did
  bool timed_out = false; // killed by the test after its time bound
  std::string out;
  std::string err;
};

inline std::ostream& operator<<(std::ostream& os, const CliResult& r) {
  os << "exit code " << r.code;
  if (r.signal != 0) os << " (killed by signal " << r.signal << ")";
  if (r.timed_out) os << " (TIMED OUT: killed by the test)";
  return os << "\n--- stdout ---\n" << r.out << "--- stderr ---\n" << r.err << "--------------";
}

// Fresh names for captured output files, unique over the whole test binary.
inline std::string next_capture_name(const std::string& what) {
  static int calls = 0;
  return "cli_" + what + "_" + std::to_string(++calls) + ".txt";
}

// Runs `vibrotriax ARGS...` through the shell with stdout and stderr captured
// into files in `dir` (fresh names on every call), after `prefix` (shell
// words such as "taskset -c 0 env OMP_NUM_THREADS=1") when given.
inline CliResult run_cli(const ScratchDir& dir, const std::vector<std::string>& args,
                         const std::string& prefix = "") {
  const std::string out_path = dir.file(next_capture_name("stdout"));
  const std::string err_path = dir.file(next_capture_name("stderr"));
  std::string command = (prefix.empty() ? "" : prefix + " ") + shell_quote(kCli);
  // Appended piece by piece: `" " + std::string&&` trips GCC 12's -Wrestrict.
  for (const std::string& arg : args) command.append(" ").append(shell_quote(arg));
  command.append(" >").append(shell_quote(out_path));
  command.append(" 2>").append(shell_quote(err_path)).append(" </dev/null");
  const int status = std::system(command.c_str());
  CliResult result;
  result.code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = read_file(out_path);
  result.err = read_file(err_path);
  fs::remove(out_path);
  fs::remove(err_path);
  return result;
}

// `vibrotriax ARGS...` as a child process of the test (fork and exec, no
// shell, so pid() is the binary itself and signals reach it directly), with
// stdout and stderr captured into files in `dir`. The destructor kills a
// child that is still running.
class CliProcess {
 public:
  CliProcess(const ScratchDir& dir, const std::vector<std::string>& args)
      : out_path_(dir.file(next_capture_name("stdout"))),
        err_path_(dir.file(next_capture_name("stderr"))) {
    // Everything the child needs is prepared before fork(): between fork and
    // exec only async-signal-safe calls are allowed.
    std::vector<std::string> argv_text{kCli};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<std::string> env_text;
    for (char** e = environ; e != nullptr && *e != nullptr; ++e) env_text.emplace_back(*e);
    std::vector<char*> argv, envp;
    for (std::string& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    for (std::string& e : env_text) envp.push_back(e.data());
    envp.push_back(nullptr);
    const int in_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    const int out_fd = ::open(out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const int err_fd = ::open(err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (in_fd < 0 || out_fd < 0 || err_fd < 0)
      throw std::runtime_error("cannot open the capture files in " + dir.path().string());
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(in_fd, 0);
      ::dup2(out_fd, 1);
      ::dup2(err_fd, 2);
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      ::execve(argv[0], argv.data(), envp.data());
      ::_exit(127);
    }
    ::close(in_fd);
    ::close(out_fd);
    ::close(err_fd);
    if (pid_ < 0) throw std::runtime_error("fork failed");
  }
  ~CliProcess() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    std::error_code ignored;
    fs::remove(out_path_, ignored);
    fs::remove(err_path_, ignored);
  }
  CliProcess(const CliProcess&) = delete;
  CliProcess& operator=(const CliProcess&) = delete;

  pid_t pid() const { return pid_; }

  // Still running (reaps the child once it has exited).
  bool running() {
    if (reaped_) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      status_ = status;
    }
    return !reaped_;
  }

  void send(int sig) { ::kill(pid_, sig); }

  // Waits at most `seconds` for the child to exit; after that kills it
  // (SIGKILL) and reports timed_out.
  CliResult wait(double seconds) {
    CliResult result;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (running()) {
      if (std::chrono::steady_clock::now() > deadline) {
        result.timed_out = true;
        ::kill(pid_, SIGKILL);
        int status = 0;
        ::waitpid(pid_, &status, 0);
        reaped_ = true;
        status_ = status;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    result.code = WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
    result.signal = WIFSIGNALED(status_) ? WTERMSIG(status_) : 0;
    result.out = read_file(out_path_);
    result.err = read_file(err_path_);
    return result;
  }

  // What the child has printed so far.
  std::string err_so_far() const { return read_file(err_path_); }

 private:
  std::string out_path_, err_path_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

// run_cli without a shell and with a bound on the time: a hang fails the
// test (timed_out) instead of blocking the suite.
inline CliResult run_cli_bounded(const ScratchDir& dir, const std::vector<std::string>& args,
                                 double seconds = 120.0) {
  CliProcess process(dir, args);
  return process.wait(seconds);
}

// Polls `condition` every 2 ms for at most `seconds`; false on timeout.
inline bool wait_until(const std::function<bool()>& condition, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// ---------------------------------------------------------------------------
// A small JSON reader, independent of the project's writer. Numbers keep
// their text so that two runs can be compared character by character.

struct Json {
  enum class Kind { Null, Boolean, Number, String, Array, Object } kind = Kind::Null;
  bool boolean = false;
  std::string text;               // a string's value, a number's literal text
  std::vector<std::string> keys;  // an object's keys, in order
  std::vector<Json> values;       // an object's values or an array's items

  const Json* find(const std::string& key) const {
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == key) return &values[i];
    return nullptr;
  }
  bool has(const std::string& key) const { return find(key) != nullptr; }
  const Json& at(const std::string& key) const {
    const Json* value = find(key);
    if (value == nullptr) throw std::runtime_error("JSON: no key '" + key + "'");
    return *value;
  }
  double number() const {
    if (kind != Kind::Number) throw std::runtime_error("JSON: not a number");
    return std::strtod(text.c_str(), nullptr);
  }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}
  Json parse() {
    Json value = parse_value();
    skip_space();
    if (i_ != s_.size()) fail("trailing characters");
    return value;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("JSON: " + what + " at offset " + std::to_string(i_));
  }
  void skip_space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool consume(char c) {
    skip_space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!consume(c)) fail(std::string("expected '") + c + "'");
  }
  bool literal(const char* word) {
    const std::size_t n = std::strlen(word);
    if (s_.compare(i_, n, word) != 0) return false;
    i_ += n;
    return true;
  }
  std::string parse_string() {
    expect('"');
    std::string out;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      const char c = s_[i_++];
      if (c == '"') return out;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) fail("bad escape");
      const char e = s_[i_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (i_ + 4 > s_.size()) fail("bad \\u escape");
          const unsigned code = std::stoul(s_.substr(i_, 4), nullptr, 16);
          i_ += 4;
          out += code < 0x80 ? static_cast<char>(code) : '?';  // enough for these tests
          break;
        }
        default: fail("bad escape");
      }
    }
  }
  Json parse_value() {
    skip_space();
    if (i_ >= s_.size()) fail("unexpected end");
    Json v;
    const char c = s_[i_];
    if (c == '{') {
      v.kind = Json::Kind::Object;
      ++i_;
      if (consume('}')) return v;
      do {
        skip_space();
        v.keys.push_back(parse_string());
        expect(':');
        v.values.push_back(parse_value());
      } while (consume(','));
      expect('}');
    } else if (c == '[') {
      v.kind = Json::Kind::Array;
      ++i_;
      if (consume(']')) return v;
      do v.values.push_back(parse_value());
      while (consume(','));
      expect(']');
    } else if (c == '"') {
      v.kind = Json::Kind::String;
      v.text = parse_string();
    } else if (literal("true")) {
      v.kind = Json::Kind::Boolean;
      v.boolean = true;
    } else if (literal("false")) {
      v.kind = Json::Kind::Boolean;
    } else if (literal("null")) {
      v.kind = Json::Kind::Null;
    } else {
      const std::size_t start = i_;
      while (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) ||
                                std::strchr("+-.eE", s_[i_]) != nullptr))
        ++i_;
      if (i_ == start) fail("unexpected character");
      v.kind = Json::Kind::Number;
      v.text = s_.substr(start, i_ - start);
      char* end = nullptr;
      std::strtod(v.text.c_str(), &end);
      if (end != v.text.c_str() + v.text.size()) fail("bad number '" + v.text + "'");
    }
    return v;
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

inline Json read_json(const std::string& path) { return JsonParser(read_file(path)).parse(); }

// The rows of a CSV file as maps from the header's names to the text
// (sweep.csv: no field is quoted).
inline std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::vector<std::map<std::string, std::string>> rows;
  std::vector<std::string> header;
  for (const std::string& line : lines_of(read_file(path))) {
    std::vector<std::string> fields;
    std::istringstream in(line);
    for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
    if (header.empty()) {
      header = fields;
      continue;
    }
    EXPECT_EQ(fields.size(), header.size()) << path << ": " << line;
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < std::min(fields.size(), header.size()); ++k)
      row[header[k]] = fields[k];
    rows.push_back(row);
  }
  return rows;
}

// ---------------------------------------------------------------------------
// results.h5 through the HDF5 C library.

struct SeriesData {
  std::map<std::string, std::vector<double>> columns;
  std::map<std::string, std::string> units;
  std::map<std::string, bool> one_dimensional;
  std::optional<std::string> config;  // the root attribute
};

inline std::optional<std::string> read_string_attribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return std::nullopt;
  const hid_t attribute = H5Aopen(object, name, H5P_DEFAULT);
  if (attribute < 0) return std::nullopt;
  const hid_t type = H5Aget_type(attribute);
  std::optional<std::string> value;
  if (H5Tget_class(type) == H5T_STRING) {
    if (H5Tis_variable_str(type) > 0) {
      const hid_t memory = H5Tcopy(H5T_C_S1);
      H5Tset_size(memory, H5T_VARIABLE);
      H5Tset_cset(memory, H5Tget_cset(type));
      char* text = nullptr;
      if (H5Aread(attribute, memory, &text) >= 0 && text != nullptr) {
        value = std::string(text);
        H5free_memory(text);
      }
      H5Tclose(memory);
    } else {
      std::string text(H5Tget_size(type), '\0');
      if (H5Aread(attribute, type, text.data()) >= 0) value = text.substr(0, text.find('\0'));
    }
  }
  H5Tclose(type);
  H5Aclose(attribute);
  return value;
}

// Every dataset of the `series` group (or of `group`: `periods`) as doubles
// (HDF5 converts the int64 columns), with its `unit` attribute. Throws when
// the file cannot be read.
inline SeriesData read_series(const std::string& path, const std::string& group_name = "series") {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot open " + path + " with HDF5");
  SeriesData data;
  data.config = read_string_attribute(file, "config");
  const hid_t group = H5Gopen2(file, group_name.c_str(), H5P_DEFAULT);
  if (group < 0) {
    H5Fclose(file);
    throw std::runtime_error(path + " has no group '" + group_name + "'");
  }
  H5G_info_t info;
  H5Gget_info(group, &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256] = {};
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                       H5P_DEFAULT);
    const hid_t dataset = H5Dopen2(group, name, H5P_DEFAULT);
    if (dataset < 0) throw std::runtime_error("cannot open " + group_name + "/" + name);
    const hid_t space = H5Dget_space(dataset);
    const int rank = H5Sget_simple_extent_ndims(space);
    const hssize_t count = H5Sget_simple_extent_npoints(space);
    std::vector<double> values(static_cast<std::size_t>(std::max<hssize_t>(count, 0)));
    if (!values.empty() &&
        H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
      throw std::runtime_error("cannot read " + group_name + "/" + name);
    data.columns[name] = std::move(values);
    data.one_dimensional[name] = rank == 1;
    if (const auto unit = read_string_attribute(dataset, "unit")) data.units[name] = *unit;
    H5Sclose(space);
    H5Dclose(dataset);
  }
  H5Gclose(group);
  H5Fclose(file);
  return data;
}

}  // namespace vt_cli_test
