// Robustness of the two readers of untrusted input: vt::parse_config (TOML
// text) and vt::read_checkpoint (a file). Each is fed well over a thousand
// deterministic mutations of real inputs (a fixed-seed SplitMix64, so a
// failure names a case that reproduces everywhere) and every single one must
// end either in the reader's own clear error (ConfigError / CheckpointError
// whose message names the source or the file) or in a valid result: no other
// exception, no crash, no hang (a watchdog aborts on a case that runs too
// long, naming it), and no file written anywhere (the working directory is
// switched to an empty one while the readers run, and every directory the
// test uses is listed before and after; a checkpoint file must be left
// byte-for-byte as it was).
//
// The checkpoint mutations come in two kinds. Damaged files (truncated,
// bit-flipped, zeroed, junk) must be refused by the header and its checksum.
// Forged files carry a recomputed, correct checksum over a body whose raw
// dataset values or stored config were changed: they reach HDF5 and the
// consistency checks, and must be refused by those or read as a state whose
// indices all point inside their arrays.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <typeinfo>
#include <utility>
#include <vector>

#include "checkpoint/checkpoint.hpp"
#include "checkpoint_forgery.hpp"
#include "config/config.hpp"
#include "io/checksum.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"
#include "setup/specimen_checks.hpp"

namespace {

using namespace vt_forgery;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------
// A watchdog: a case that runs longer than its bound aborts the test binary
// with the case's name, instead of hanging the suite.

class Watchdog {
 public:
  Watchdog() : thread_([this] { watch(); }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  void arm(const std::string& label, double seconds) {
    std::lock_guard<std::mutex> lock(mutex_);
    label_ = label;
    deadline_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(seconds));
    armed_ = true;
  }
  void disarm() {
    std::lock_guard<std::mutex> lock(mutex_);
    armed_ = false;
  }

 private:
  void watch() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      wake_.wait_for(lock, std::chrono::milliseconds(50));
      if (armed_ && Clock::now() > deadline_) {
        std::fprintf(stderr, "\nHANG: %s did not finish in its time bound; aborting\n",
                     label_.c_str());
        std::fflush(stderr);
        std::abort();
      }
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool armed_ = false;
  std::string label_;
  Clock::time_point deadline_;
  std::thread thread_;
};

// Seconds since `start`.
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A generous bound on one reader call: they take milliseconds, but a
// sanitizer build on a loaded machine is 10-50x slower.
constexpr double kCaseSeconds = 5.0;     // a case slower than this fails the test
constexpr double kWatchdogSeconds = 60;  // ... and one slower than this aborts it

// ---------------------------------------------------------------------------
// Files and directories.

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// Every entry under `dir` (recursively) with its size, for before/after
// comparisons.
std::map<std::string, std::uintmax_t> listing(const fs::path& dir) {
  std::map<std::string, std::uintmax_t> entries;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    std::error_code size_ec;
    const std::uintmax_t size = it->is_regular_file(size_ec) ? it->file_size(size_ec) : 0;
    entries[fs::relative(it->path(), dir).string()] = size;
  }
  return entries;
}

std::string describe_listing(const std::map<std::string, std::uintmax_t>& entries) {
  std::string text;
  for (const auto& [name, size] : entries) text += "  " + name + " (" + std::to_string(size) + " bytes)\n";
  return text.empty() ? "  (empty)\n" : text;
}

// The test's own scratch tree: `root/cwd` is an empty working directory
// while the readers run; `root/inputs` holds the files fed to them.
class Sandbox {
 public:
  explicit Sandbox(const std::string& tag)
      : root_(fs::path(::testing::TempDir()) / ("vt_robustness_" + tag + "_" + std::to_string(::getpid()))) {
    fs::remove_all(root_);
    fs::create_directories(root_ / "cwd");
    fs::create_directories(root_ / "inputs");
    previous_cwd_ = fs::current_path();
  }
  ~Sandbox() {
    std::error_code ec;
    fs::current_path(previous_cwd_, ec);
    fs::remove_all(root_, ec);
  }
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  void enter() { fs::current_path(root_ / "cwd"); }
  void leave() { fs::current_path(previous_cwd_); }
  const fs::path& root() const { return root_; }
  fs::path inputs() const { return root_ / "inputs"; }
  fs::path cwd() const { return root_ / "cwd"; }

 private:
  fs::path root_;
  fs::path previous_cwd_;
};

// Printable excerpt of arbitrary bytes, for failure messages.
std::string excerpt(const std::string& bytes, std::size_t limit = 400) {
  std::string out;
  for (std::size_t i = 0; i < bytes.size() && i < limit; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c == '\n') out += "\\n\n";
    else if (c >= 0x20 && c < 0x7f) out += static_cast<char>(c);
    else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  if (bytes.size() > limit) out += "... (" + std::to_string(bytes.size()) + " bytes)";
  return out;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}

// ---------------------------------------------------------------------------
// Config mutations.

struct ConfigCase {
  std::string kind;
  std::string text;
  std::vector<std::string> overrides;
};

// Lines of the form `key = value` (not sections, comments, blank lines).
std::vector<std::size_t> assignment_lines(const std::vector<std::string>& lines) {
  std::vector<std::size_t> found;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto eq = lines[i].find('=');
    const auto first = lines[i].find_first_not_of(" \t");
    if (eq != std::string::npos && first != std::string::npos && lines[i][first] != '#' &&
        lines[i][first] != '[')
      found.push_back(i);
  }
  return found;
}

// Replaces the value of one random `key = value` line (keeping its comment off).
std::string replace_a_value(Rng& rng, const std::string& text, const std::string& value) {
  std::vector<std::string> lines = split_lines(text);
  const auto candidates = assignment_lines(lines);
  if (candidates.empty()) return text + "\n[particles]\nradius = " + value + "\n";
  std::string& line = lines[rng.pick(candidates)];
  line = line.substr(0, line.find('=') + 1) + " " + value;
  return join_lines(lines);
}

const std::vector<std::string> kWrongTypes = {
    "\"text\"", "'literal'", "true", "false", "[1, 2, 3]", "[]", "{ a = 1 }", "{}",
    "1979-05-27", "07:32:00", "1979-05-27T07:32:00Z", "\"\"", "\"\"\"multi\nline\"\"\"",
    "1.5", "2", "-7", "0x1F", "0o17", "0b101", "1_000", "[[1], [2.0]]", "\"0.01\"",
    "yes", "on", "null", "None", "", "=", "1 2", "1.0.0", ".5", "5.", "1e", "--1"};

const std::vector<std::string> kHugeNumbers = {
    "1e308", "-1e308", "1.7976931348623157e308", "1e309", "-1e309", "4.9e-324", "1e-320",
    "2.2250738585072014e-308", "9223372036854775807", "-9223372036854775808",
    "9223372036854775808", "99999999999999999999999", "-99999999999999999999", "0", "-0",
    "0.0", "-0.0", "1e100", "1e-100", "123456789012345678901234567890.0", "+1e30", "1e+300",
    "0.000000000000000000000000000000000000001"};

const std::vector<std::string> kNonFinite = {"nan", "+nan", "-nan", "inf", "+inf", "-inf",
                                             "NaN", "Inf", "infinity", "nan.0", "1e999"};

const std::vector<std::string> kKeyNames = [] {
  std::vector<std::string> names;
  for (const auto& [key, value] : vt::key_values(vt::Config{})) names.push_back(key);
  return names;
}();

std::string random_identifier(Rng& rng) {
  static const std::string letters = "abcdefghijklmnopqrstuvwxyz_";
  std::string id;
  const std::size_t length = 1 + rng.below(14);
  for (std::size_t i = 0; i < length; ++i) id += letters[rng.below(letters.size())];
  return id;
}

// A key that exists, one off by a typo, or a made-up one.
std::string random_key(Rng& rng) {
  std::string key = rng.pick(kKeyNames);
  switch (rng.below(4)) {
    case 0: return key;
    case 1: key[rng.below(key.size())] = static_cast<char>('a' + rng.below(26)); return key;
    case 2: return key.substr(0, key.find('.') + 1) + random_identifier(rng);
    default: return random_identifier(rng) + "." + random_identifier(rng);
  }
}

std::string random_value(Rng& rng) {
  switch (rng.below(5)) {
    case 0: return rng.pick(kWrongTypes);
    case 1: return rng.pick(kHugeNumbers);
    case 2: return rng.pick(kNonFinite);
    case 3: return std::to_string(static_cast<std::int64_t>(rng.next() % 4000) - 1000);
    default: {
      char text[64];
      const double mantissa = static_cast<double>(rng.next() % 100000) / 1000.0;
      std::snprintf(text, sizeof text, "%.17ge%d", mantissa,
                    static_cast<int>(rng.below(40)) - 20);
      return text;
    }
  }
}

ConfigCase mutate_config(Rng& rng, const std::vector<std::string>& seeds, int kind) {
  const std::string& seed = rng.pick(seeds);
  ConfigCase c;
  switch (kind) {
    case 0:
      c.kind = "truncated";
      c.text = seed.substr(0, rng.below(seed.size() + 1));
      break;
    case 1:
      c.kind = "bit flips";
      c.text = seed;
      flip_bits(rng, c.text, 0, c.text.size(), 1 + static_cast<int>(rng.below(8)));
      break;
    case 2:
      c.kind = "wrong type";
      c.text = replace_a_value(rng, seed, rng.pick(kWrongTypes));
      break;
    case 3:
      c.kind = "huge or tiny number";
      c.text = replace_a_value(rng, seed, rng.pick(kHugeNumbers));
      break;
    case 4:
      c.kind = "NaN or infinity";
      c.text = replace_a_value(rng, seed, rng.pick(kNonFinite));
      break;
    case 5: {
      c.kind = "empty or blank";
      const std::vector<std::string> blanks = {"", " ", "\n", "\n\n\n", "\t", "#", "# only a comment\n",
                                               "\r\n", "\xEF\xBB\xBF", "[particles]\n", "[cell]",
                                               "[particles]\n[cell]\n[random]\n"};
      c.text = rng.pick(blanks) + std::string(rng.below(3), ' ');
      break;
    }
    case 6:
      c.kind = "binary junk";
      c.text = random_bytes(rng, rng.below(2048));
      if (rng.chance(30)) c.text = seed.substr(0, rng.below(seed.size())) + c.text;
      break;
    case 7: {
      c.kind = "deleted lines";
      std::vector<std::string> lines = split_lines(seed);
      for (std::size_t k = 1 + rng.below(5); k > 0 && !lines.empty(); --k)
        lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(rng.below(lines.size())));
      c.text = join_lines(lines);
      break;
    }
    case 8: {
      c.kind = "duplicated lines";
      std::vector<std::string> lines = split_lines(seed);
      for (std::size_t k = 1 + rng.below(3); k > 0 && !lines.empty(); --k) {
        const std::string line = lines[rng.below(lines.size())];
        lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(rng.below(lines.size() + 1)), line);
      }
      c.text = join_lines(lines);
      break;
    }
    case 9: {
      c.kind = "random keys";
      std::vector<std::string> lines = split_lines(seed);
      const std::string key = random_key(rng);
      std::string line;
      switch (rng.below(4)) {
        case 0: line = key.substr(key.find('.') + 1) + " = " + random_value(rng); break;
        case 1: line = "[" + random_identifier(rng) + "]"; break;
        case 2: line = key + " = " + random_value(rng); break;  // a dotted key
        default: line = "[" + key.substr(0, key.find('.')) + "]\n" +
                        key.substr(key.find('.') + 1) + " = " + random_value(rng);
      }
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(rng.below(lines.size() + 1)), line);
      c.text = join_lines(lines);
      break;
    }
    case 10: {
      c.kind = "shuffled lines";
      std::vector<std::string> lines = split_lines(seed);
      for (std::size_t i = lines.size(); i > 1; --i) std::swap(lines[i - 1], lines[rng.below(i)]);
      c.text = join_lines(lines);
      break;
    }
    case 11: {
      c.kind = "overrides";
      c.text = seed;
      const std::vector<std::string> shapes = {"{k}={v}", "{k} = {v}", "{k}=", "={v}", "{k}",
                                               "", "=", "{k}=={v}", " {k} ={v} "};
      for (std::size_t k = 1 + rng.below(3); k > 0; --k) {
        std::string shape = rng.pick(shapes);
        const std::string key = random_key(rng), value = random_value(rng);
        if (const auto at = shape.find("{k}"); at != std::string::npos) shape.replace(at, 3, key);
        if (const auto at = shape.find("{v}"); at != std::string::npos) shape.replace(at, 3, value);
        c.overrides.push_back(shape);
      }
      break;
    }
    case 12: {
      c.kind = "structure";
      const std::size_t depth = 1 + rng.below(3000);
      switch (rng.below(8)) {
        case 0: c.text = "[particles]\ncount = " + std::string(depth, '[') + std::string(depth, ']'); break;
        case 1: c.text = "[particles]\ncount = " + std::string(depth, '['); break;
        case 2: c.text = "x = " + std::string(depth, '{'); break;
        case 3: c.text = "[[particles]]\ncount = 10\n[[particles]]\ncount = 20\n"; break;
        case 4: c.text = "[particles]\ninitial_file = \"" + std::string(depth * 50, 'a') + "\"\n"; break;
        case 5: c.text = std::string(depth, '[') + "particles" + std::string(depth, ']'); break;
        case 6: c.text = "particles = { count = 10, radius = 0.01 }\n" + seed; break;
        default: c.text = seed + "\n[particles.sub]\nx = 1\n"; break;
      }
      break;
    }
    default: {
      c.kind = "in-type values";
      // Plausible numbers of the right type over many magnitudes: most
      // parse, and exercise the range and cross-field checks.
      std::vector<std::string> lines = split_lines(seed);
      const auto candidates = assignment_lines(lines);
      for (std::size_t k = 1 + rng.below(3); k > 0 && !candidates.empty(); --k) {
        std::string& line = lines[rng.pick(candidates)];
        const std::string value = line.substr(line.find('=') + 1);
        const bool is_float = value.find_first_of(".e") != std::string::npos;
        std::string replacement;
        if (is_float) {
          char text[64];
          std::snprintf(text, sizeof text, "%s%.6ge%d", rng.chance(15) ? "-" : "",
                        1.0 + static_cast<double>(rng.below(9000)) / 1000.0,
                        static_cast<int>(rng.below(24)) - 12);
          replacement = text;
        } else if (value.find_first_of("0123456789") != std::string::npos) {
          replacement = std::to_string(static_cast<std::int64_t>(rng.below(5000)) - 50);
        } else {
          replacement = rng.chance(50) ? "true" : "false";
        }
        line = line.substr(0, line.find('=') + 1) + " " + replacement;
      }
      c.text = join_lines(lines);
    }
  }
  return c;
}

// How many mutations to try: the full campaign unless VT_ROBUSTNESS_CASES
// asks for fewer (the sanitizer build's fast subset in CI, where each case
// costs about ten times more; scripts/sanitize.sh). The cases are the same
// fixed-seed sequence either way, cut short; at least one of each kind.
int case_count(int full, int kinds) {
  const char* text = std::getenv("VT_ROBUSTNESS_CASES");
  if (text == nullptr || *text == '\0') return full;
  return std::clamp(std::atoi(text), kinds, full);
}

// The error names where the bad input came from: the source name, an
// override, or (for validate()'s cross-field checks, which name no source)
// at least one of the keys involved.
enum class Named { Source, KeyOnly, Nothing };

Named what_is_named(const std::string& message, const std::string& source, bool has_overrides) {
  if (message.find(source) != std::string::npos) return Named::Source;
  if (has_overrides && message.find("--set") != std::string::npos) return Named::Source;
  for (const std::string& key : kKeyNames)
    if (message.find(key) != std::string::npos) return Named::KeyOnly;
  return Named::Nothing;
}

std::vector<std::string> config_seeds() {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(fs::path(VT_SOURCE_DIR) / "configs"))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());  // a fixed order: the cases must not depend on readdir
  std::vector<std::string> seeds;
  for (const fs::path& file : files) seeds.push_back(read_bytes(file));
  seeds.push_back(vt::to_toml(vt::Config{}));
  return seeds;
}

TEST(RobustnessConfig, MutatedConfigsEndInAConfigErrorOrAValidConfig) {
  constexpr int kKinds = 14;
  const int kCases = case_count(1400, kKinds);
  const std::vector<std::string> seeds = config_seeds();
  ASSERT_GE(seeds.size(), 4u);
  Sandbox sandbox("config");
  const auto before = listing(sandbox.root());
  Rng rng(0x5eed2026c0f16ull);
  Watchdog watchdog;
  std::map<std::string, std::array<int, 3>> outcomes;  // kind -> valid, error, error without source
  int valid = 0, errors = 0, key_only = 0;
  double slowest = 0.0;
  std::string slowest_case;
  const auto test_start = Clock::now();

  int failures = 0;
  sandbox.enter();
  for (int i = 0; i < kCases && failures < 20; ++i) {
    const ConfigCase c = mutate_config(rng, seeds, i % kKinds);
    const std::string source = "mutant-" + std::to_string(i) + ".toml";
    const std::string label = "config case " + std::to_string(i) + " (" + c.kind + ")";
    auto describe = [&] {
      std::string text = label + "\n--- text ---\n" + excerpt(c.text) + "\n--- overrides ---\n";
      for (const std::string& o : c.overrides) text += "  " + excerpt(o, 200) + "\n";
      return text;
    };
    bool ok = true;
    auto fail = [&](const std::string& why) {
      ok = false;
      ADD_FAILURE() << why << "\n" << describe();
    };
    watchdog.arm(label, kWatchdogSeconds);
    const auto start = Clock::now();
    try {
      const vt::Config config = vt::parse_config(c.text, source, c.overrides);
      vt::check_specimen(config, vt::SpecimenFiles::to_read, source);  // as a run reads it
      try {
        vt::validate(config);
      } catch (const vt::ConfigError& e) {
        fail(std::string("parse_config let through a config that validate() refuses: ") + e.what());
      }
      try {
        const vt::Config again = vt::parse_config(vt::to_toml(config), source + ":round-trip");
        if (!(again == config)) fail("a parsed config must read back equal from its to_toml");
      } catch (const std::exception& e) {
        fail(std::string("the to_toml of a parsed config does not read back: ") + e.what() +
             "\n--- to_toml ---\n" + vt::to_toml(config));
      }
      ++valid;
      ++outcomes[c.kind][0];
    } catch (const vt::ConfigError& e) {
      const std::string message = e.what();
      const Named named = what_is_named(message, source, !c.overrides.empty());
      if (named == Named::Nothing)
        fail("the error names neither the source, an override nor a key: '" + message + "'");
      ++errors;
      ++outcomes[c.kind][1];
      if (named == Named::KeyOnly) {
        ++key_only;
        ++outcomes[c.kind][2];
      }
    } catch (const std::exception& e) {
      fail(std::string("not a ConfigError: ") + typeid(e).name() + ": " + e.what());
    } catch (...) {
      fail("a non-standard exception");
    }
    const double seconds = seconds_since(start);
    watchdog.disarm();
    if (seconds > slowest) {
      slowest = seconds;
      slowest_case = label;
    }
    if (seconds >= kCaseSeconds) fail("too slow: " + std::to_string(seconds) + " s");
    if (!ok) ++failures;
  }
  sandbox.leave();

  EXPECT_TRUE(listing(sandbox.cwd()).empty())
      << "parse_config wrote into its working directory:\n" << describe_listing(listing(sandbox.cwd()));
  EXPECT_EQ(listing(sandbox.root()), before) << "files appeared:\n"
                                             << describe_listing(listing(sandbox.root()));
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(valid + errors, kCases);
  // The mutations must reach both outcomes, or the test tests little.
  EXPECT_GT(valid, kCases / 14);      // 100 of the full 1400
  EXPECT_GT(errors, kCases * 5 / 14);  // 500 of the full 1400
  std::printf("[ robustness ] %d configs: %d valid (validate + round trip ok), %d ConfigError "
              "(%d name keys but not the source: validate()'s cross-field checks); "
              "slowest %.3f s (%s); total %.1f s\n",
              kCases, valid, errors, key_only, slowest, slowest_case.c_str(),
              seconds_since(test_start));
  for (const auto& [kind, n] : outcomes)
    std::printf("[ robustness ]   %-20s valid %4d  error %4d  (key only %d)\n", kind.c_str(), n[0],
                n[1], n[2]);
}

// ---------------------------------------------------------------------------
// Checkpoint mutations.

struct CheckpointCase {
  std::string kind;
  std::string bytes;
  bool forged = false;  // carries a correct checksum
};

const std::vector<std::string> kHeaderForgeries = {
    "vibrotriax checkpoint\nformat 3\nchecksum {sum}\n",
    "vibrotriax checkpoint\nformat 1\nchecksum {sum}\n",  // the older format
    "vibrotriax checkpoint\nformat 999999999999\nchecksum {sum}\n",
    "vibrotriax checkpoint\nformat 99999999999999999999999\nchecksum {sum}\n",
    "vibrotriax checkpoint\nformat -1\nchecksum 0000000000000000\n",
    "vibrotriax checkpoint\nformat 0\nchecksum {sum}x\n",
    "vibrotriax checkpoint\nformat 2\nchecksum \n",
    "vibrotriax checkpoint\nformat 2\nchecksum {sum}{sum}{sum}\n",
    "vibrotriax checkpoint\nformat 2\nchecksum 12345\n",
    "vibrotriax checkpoint\nformat 2\n",
    "vibrotriax checkpoint\nformat one\nchecksum {sum}\n",
    "vibrotriax checkpoint\r\nformat 2\r\nchecksum {sum}\r\n",
    "vibrotriax checkpoint\n",
    "vibrotriax  checkpoint\nformat 2\nchecksum {sum}\n",
    "VIBROTRIAX CHECKPOINT\nformat 2\nchecksum {sum}\n",
    "",
    "\x89HDF\r\n\x1a\n",
    "vibrotriax checkpoint\nformat 2\nchecksum %s%s%s%n\n",
    "vibrotriax checkpoint\nformat 2\nchecksum {sum}\n" + std::string(480, 'A'),
};

std::string forged_header(Rng& rng, const std::string& bytes) {
  std::string header = rng.pick(kHeaderForgeries);
  char sum[32];
  std::snprintf(sum, sizeof sum, "%016llx",
                static_cast<unsigned long long>(
                    checkpoint_checksum(bytes.data() + kHeaderBytes, bytes.size() - kHeaderBytes)));
  for (auto at = header.find("{sum}"); at != std::string::npos; at = header.find("{sum}"))
    header.replace(at, 5, sum);
  header.resize(kHeaderBytes, rng.chance(80) ? '\0' : static_cast<char>(rng.next() & 0xff));
  return header;
}

CheckpointCase mutate_checkpoint(Rng& rng, const std::string& base, const std::vector<RawData>& raw,
                                 std::size_t config_offset, std::size_t config_bytes, int kind) {
  CheckpointCase c;
  c.bytes = base;
  const std::size_t size = base.size();
  switch (kind) {
    case 0: {
      c.kind = "truncated";
      const std::vector<std::size_t> edges = {0, 1, 21, 22, kHeaderBytes - 1, kHeaderBytes,
                                              kHeaderBytes + 1, size / 2, size - 8, size - 1};
      c.bytes.resize(rng.chance(20) ? std::min(rng.pick(edges), size) : rng.below(size));
      break;
    }
    case 1:
      c.kind = "header bit flips";
      flip_bits(rng, c.bytes, 0, rng.chance(70) ? 64 : kHeaderBytes, 1 + static_cast<int>(rng.below(3)));
      break;
    case 2:
      c.kind = "body bit flips";
      flip_bits(rng, c.bytes, kHeaderBytes, size, 1 + static_cast<int>(rng.below(3)));
      break;
    case 3: {
      c.kind = "zeroed range";
      const std::size_t at = rng.below(size);
      const std::size_t n = std::min(size - at, 1 + rng.below(rng.chance(50) ? 64 : 8192));
      std::fill_n(c.bytes.begin() + static_cast<std::ptrdiff_t>(at), n, '\0');
      break;
    }
    case 4: {
      c.kind = "junk range";
      const std::size_t at = rng.below(size);
      const std::size_t n = std::min(size - at, 1 + rng.below(4096));
      c.bytes.replace(at, n, random_bytes(rng, n));
      break;
    }
    case 5:
      c.kind = "junk file";
      c.bytes = random_bytes(rng, rng.below(size + size / 4));
      if (rng.chance(40)) c.bytes = "vibrotriax checkpoint\nformat 2\nchecksum " + c.bytes;
      break;
    case 6:
      c.kind = "appended";
      c.bytes += rng.chance(50) ? std::string(1 + rng.below(10000), '\0')
                                : random_bytes(rng, 1 + rng.below(10000));
      break;
    case 7:
      c.kind = "forged header";
      c.bytes.replace(0, kHeaderBytes, forged_header(rng, c.bytes));
      break;
    case 8: {
      // A correct checksum over changed values: only the consistency checks
      // (and HDF5's own) stand between these and the solver.
      c.kind = "forged: value bits";
      c.forged = true;
      const RawData& d = rng.pick(raw);
      flip_bits(rng, c.bytes, d.offset, d.offset + d.bytes, 1 + static_cast<int>(rng.below(4)));
      reseal(c.bytes);
      break;
    }
    case 9: {
      c.kind = "forged: extreme value";
      c.forged = true;
      const RawData& d = rng.pick(raw);
      const std::size_t at = d.offset + d.element * rng.below(d.bytes / d.element);
      if (d.integer) {
        const std::vector<std::int64_t> values = {-1, 0, 1, 5, 6, 255, 40, 41, 1 << 20,
                                                  std::numeric_limits<std::int32_t>::max(),
                                                  std::numeric_limits<std::int32_t>::min(),
                                                  std::numeric_limits<std::int64_t>::max(),
                                                  std::numeric_limits<std::int64_t>::min()};
        const std::int64_t v = rng.pick(values);
        if (d.element == 8) std::memcpy(c.bytes.data() + at, &v, 8);
        else if (d.element == 4) {
          const auto v32 = static_cast<std::int32_t>(v);
          std::memcpy(c.bytes.data() + at, &v32, 4);
        } else {
          c.bytes[at] = static_cast<char>(v);
        }
      } else {
        const std::vector<double> values = {std::numeric_limits<double>::quiet_NaN(),
                                            std::numeric_limits<double>::infinity(),
                                            -std::numeric_limits<double>::infinity(), 0.0, -0.0,
                                            1e308, -1e308, 4.9e-324, -1.0};
        const double v = rng.pick(values);
        std::memcpy(c.bytes.data() + at, &v, 8);
      }
      reseal(c.bytes);
      break;
    }
    case 10: {
      c.kind = "forged: config text";
      c.forged = true;
      if (config_bytes > 0) {
        const std::size_t at = config_offset + rng.below(config_bytes);
        if (rng.chance(50)) {
          flip_bits(rng, c.bytes, at, std::min(at + 16, config_offset + config_bytes), 1);
        } else {
          const std::string junk = rng.pick(kHugeNumbers);
          c.bytes.replace(at, std::min(junk.size(), config_offset + config_bytes - at), junk, 0,
                          std::min(junk.size(), config_offset + config_bytes - at));
        }
      }
      reseal(c.bytes);
      break;
    }
    default: {
      c.kind = "forged: zeroed values";
      c.forged = true;
      const RawData& d = rng.pick(raw);
      const std::size_t n = std::max<std::size_t>(1, rng.below(d.bytes));
      const std::size_t at = d.offset + rng.below(d.bytes - n + 1);
      std::fill_n(c.bytes.begin() + static_cast<std::ptrdiff_t>(at), n, '\0');
      reseal(c.bytes);
    }
  }
  return c;
}

// What the solver indexes with, checked independently of the reader: a state
// that read_checkpoint accepts must satisfy all of it.
std::string index_problem(const vt::Checkpoint& c) {
  const auto& p = c.sim.particles;
  const std::size_t n = p.size();
  for (const auto* a : {&p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.radius})
    if (a->size() != n) return "particle arrays differ in length";
  if (p.id.size() != n) return "particle ids";
  const auto& pc = c.sim.pairs;
  const std::size_t m = pc.size();
  if (pc.b.size() != m || pc.b_slot.size() != m || pc.fx.size() != m || pc.mz.size() != m ||
      pc.kn.size() != (pc.alike.has_value() ? 0 : m) || pc.ftx.size() != m)
    return "pair arrays differ in length";
  // Before the first step (never built) there are no slots and no index
  // arrays at all; the first step builds them.
  const auto& built = c.sim.neighbors.last_build();
  const bool never_built = built.builds == 0 && m == 0 && c.sim.wall_contacts.size() == 0 &&
                           pc.a_begin.empty() && pc.b_begin.empty() &&
                           c.sim.wall_contacts.particle_begin.empty() && built.x.empty() &&
                           built.y.empty() && built.z.empty();
  if (never_built) return "";
  if (pc.a_begin.size() != n + 1 || pc.b_begin.size() != n + 1) return "pair index length";
  for (std::size_t s = 0; s < m; ++s)
    if (pc.a[s] < 0 || static_cast<std::size_t>(pc.a[s]) >= n || pc.b[s] < 0 ||
        static_cast<std::size_t>(pc.b[s]) >= n || pc.b_slot[s] < 0 ||
        static_cast<std::size_t>(pc.b_slot[s]) >= m)
      return "a pair index out of range";
  for (const auto* offsets : {&pc.a_begin, &pc.b_begin})
    for (std::size_t i = 0; i < n; ++i)
      if ((*offsets)[i] < 0 || (*offsets)[i] > (*offsets)[i + 1] ||
          static_cast<std::size_t>((*offsets)[i + 1]) > m)
        return "a pair offset out of range";
  // Which slots the force sum credits to which sphere: (a, b) ascending, the
  // CSR ranges holding exactly each sphere's slots, b_slot a permutation.
  for (std::size_t s = 1; s < m; ++s)
    if (std::pair(pc.a[s - 1], pc.b[s - 1]) >= std::pair(pc.a[s], pc.b[s]))
      return "pair slots not sorted by (a, b)";
  std::vector<vt::Index> listed(pc.b_slot.begin(), pc.b_slot.end());
  std::sort(listed.begin(), listed.end());
  for (std::size_t s = 0; s < m; ++s)
    if (listed[s] != static_cast<vt::Index>(s)) return "b_slot is not a permutation";
  for (std::size_t i = 0; i < n; ++i) {
    for (vt::Index s = pc.a_begin[i]; s < pc.a_begin[i + 1]; ++s)
      if (pc.a[static_cast<std::size_t>(s)] != static_cast<vt::Index>(i))
        return "a pair slot outside its a's range";
    for (vt::Index t = pc.b_begin[i]; t < pc.b_begin[i + 1]; ++t)
      if (pc.b[static_cast<std::size_t>(pc.b_slot[static_cast<std::size_t>(t)])] !=
          static_cast<vt::Index>(i))
        return "a pair slot listed under another b";
  }
  const auto& wc = c.sim.wall_contacts;
  const std::size_t k = wc.size();
  if (wc.wall.size() != k || wc.fx.size() != k || wc.mz.size() != k || wc.kn.size() != (wc.alike.has_value() ? 0 : k) ||
      wc.particle_begin.size() != n + 1)
    return "wall contact arrays differ in length";
  for (std::size_t s = 0; s < k; ++s)
    if (wc.particle[s] < 0 || static_cast<std::size_t>(wc.particle[s]) >= n || wc.wall[s] < 0 ||
        wc.wall[s] > 5)
      return "a wall contact index out of range";
  for (std::size_t i = 0; i < n; ++i)
    if (wc.particle_begin[i] < 0 || wc.particle_begin[i] > wc.particle_begin[i + 1] ||
        static_cast<std::size_t>(wc.particle_begin[i + 1]) > k)
      return "a wall contact offset out of range";
  for (std::size_t i = 0; i < n; ++i)
    for (vt::Index s = wc.particle_begin[i]; s < wc.particle_begin[i + 1]; ++s)
      if (wc.particle[static_cast<std::size_t>(s)] != static_cast<vt::Index>(i))
        return "a wall contact outside its particle's range";
  const auto& last = c.sim.neighbors.last_build();
  if (last.x.size() != n || last.y.size() != n || last.z.size() != n) return "neighbour positions";
  const int stage = static_cast<int>(c.protocol.stage);
  if (stage < 1 || stage > 3) return "stage";
  for (const vt::Wall& w : c.sim.cell.walls)
    if (static_cast<int>(w.mode) > 2) return "wall mode";
  return "";
}

TEST(RobustnessCheckpoint, MutatedCheckpointsEndInACheckpointErrorOrAConsistentState) {
  constexpr int kKinds = 12;
  const int kCases = case_count(1200, kKinds);
  Sandbox sandbox("checkpoint");
  const fs::path base_path = sandbox.root() / "base.h5";
  const std::string base = write_base_checkpoint(base_path);
  ASSERT_GT(base.size(), 4 * kHeaderBytes);
  // The unmutated file reads, and its raw values are where HDF5 says.
  const vt::Checkpoint original = vt::read_checkpoint(base_path.string());
  ASSERT_EQ(index_problem(original), "");
  const std::vector<RawData> raw = raw_datasets(base_path);
  ASSERT_GT(raw.size(), 40u);
  {
    const auto it = std::find_if(raw.begin(), raw.end(),
                                 [](const RawData& d) { return d.name == "particles/x"; });
    ASSERT_NE(it, raw.end());
    ASSERT_EQ(it->bytes, original.sim.particles.size() * sizeof(double));
    ASSERT_EQ(std::memcmp(base.data() + it->offset, original.sim.particles.x.data(), it->bytes), 0)
        << "H5Dget_offset does not point at the values";
  }
  const std::size_t config_offset = base.find("[particles]");
  ASSERT_NE(config_offset, std::string::npos);
  const std::size_t config_end = base.find("[random]", config_offset);
  ASSERT_NE(config_end, std::string::npos);
  const std::size_t config_bytes = config_end - config_offset + 20;

  const auto before = listing(sandbox.root());
  Rng rng(0xc0ffee2026ull);
  Watchdog watchdog;
  std::map<std::string, std::array<int, 2>> outcomes;  // kind -> accepted, refused
  int accepted = 0, refused = 0;
  double slowest = 0.0;
  std::string slowest_case;
  const auto test_start = Clock::now();
  int failures = 0;

  sandbox.enter();
  for (int i = 0; i < kCases && failures < 20; ++i) {
    const CheckpointCase c = mutate_checkpoint(rng, base, raw, config_offset, config_bytes, i % kKinds);
    const fs::path input = sandbox.inputs() / ("case-" + std::to_string(i) + ".h5");
    write_bytes(input, c.bytes);
    const auto written_time = fs::last_write_time(input);
    const std::string label = "checkpoint case " + std::to_string(i) + " (" + c.kind + ", " +
                              std::to_string(c.bytes.size()) + " bytes)";
    watchdog.arm(label, kWatchdogSeconds);
    const auto start = Clock::now();
    bool ok = true;
    try {
      const vt::Checkpoint read = vt::read_checkpoint(input.string());
      const std::string problem = index_problem(read);
      if (!problem.empty()) {
        ok = false;
        ADD_FAILURE() << label << ": read_checkpoint accepted an inconsistent state: " << problem;
      }
      if (!c.forged && c.bytes.compare(kHeaderBytes, std::string::npos, base, kHeaderBytes) != 0) {
        // A damaged body passed the checksum: there is no known way for
        // that to happen (the format-1 checksum let changes confined to the
        // top bytes of words cancel; format 2 mixes every word fully).
        std::size_t first = kHeaderBytes, differing = 0;
        for (std::size_t k = c.bytes.size(); k-- > kHeaderBytes;)
          if (k >= base.size() || c.bytes[k] != base[k]) {
            first = k;
            ++differing;
          }
        ok = false;
        ADD_FAILURE() << label << ": a file whose body changed under its checksum was accepted ("
                      << differing << " bytes differ, the first at offset " << first << ")";
      }
      ++accepted;
      ++outcomes[c.kind][0];
    } catch (const vt::CheckpointError& e) {
      const std::string message = e.what();
      if (message.find(input.string()) == std::string::npos) {
        ok = false;
        ADD_FAILURE() << label << ": the error does not name the file: " << message;
      }
      ++refused;
      ++outcomes[c.kind][1];
    } catch (const std::exception& e) {
      ok = false;
      ADD_FAILURE() << label << ": not a CheckpointError: " << typeid(e).name() << ": " << e.what();
    } catch (...) {
      ok = false;
      ADD_FAILURE() << label << ": a non-standard exception";
    }
    const double seconds = seconds_since(start);
    watchdog.disarm();
    if (seconds > slowest) {
      slowest = seconds;
      slowest_case = label;
    }
    if (seconds >= kCaseSeconds) {
      ok = false;
      ADD_FAILURE() << label << ": too slow (" << seconds << " s)";
    }
    // Reading wrote nothing: not into the input, not beside it, not here.
    if (read_bytes(input) != c.bytes || fs::last_write_time(input) != written_time) {
      ok = false;
      ADD_FAILURE() << label << ": the input file was modified by reading it";
    }
    const auto inputs = listing(sandbox.inputs());
    if (inputs.size() != 1 || !listing(sandbox.cwd()).empty()) {
      ok = false;
      ADD_FAILURE() << label << ": reading created files:\n" << describe_listing(inputs)
                    << describe_listing(listing(sandbox.cwd()));
    }
    if (!ok) ++failures;
    fs::remove(input);
  }
  sandbox.leave();

  EXPECT_EQ(listing(sandbox.root()), before) << "files appeared:\n"
                                             << describe_listing(listing(sandbox.root()));
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(accepted + refused, kCases);
  // Damage that always changes the body, or the header's required lines,
  // is refused every time.
  for (const char* kind : {"truncated", "body bit flips", "junk file", "appended", "junk range"})
    EXPECT_EQ(outcomes[kind][0], 0) << kind;
  EXPECT_GT(refused, kCases / 2);
  std::printf("[ robustness ] %d checkpoints: %d refused with a CheckpointError naming the file, "
              "%d accepted (consistent); slowest %.3f s (%s); total %.1f s\n",
              kCases, refused, accepted, slowest, slowest_case.c_str(),
              seconds_since(test_start));
  for (const auto& [kind, n] : outcomes)
    std::printf("[ robustness ]   %-22s accepted %4d  refused %4d\n", kind.c_str(), n[0], n[1]);
}

}  // namespace
