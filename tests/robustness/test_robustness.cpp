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
#include "checkpoint_mutations.hpp"
#include "config/config.hpp"
#include "config_mutations.hpp"
#include "files.hpp"
#include "io/checksum.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"
#include "setup/specimen_checks.hpp"

namespace {

using vt_test::read_file;
using vt_test::write_file;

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
  for (const fs::path& file : files) seeds.push_back(read_file(file));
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
    write_file(input, c.bytes);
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
    if (read_file(input) != c.bytes || fs::last_write_time(input) != written_time) {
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
