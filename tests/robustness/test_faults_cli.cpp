// Fault injection through the real command line (configs/small.toml, one
// thread): what a run does when its output directory cannot be written, when
// the disk fills up, when a particle goes NaN, and when the time step is too
// large for the contact law. Each fault must end in exit 1 or 2 with an error
// that names the file, step or key, never in a crash, a hang or a silent
// result; and what had been written before the fault must stay usable.
//
// Covered elsewhere, not repeated here (tests/test_checkpoint_cli.cpp):
//   - kill -9 in the middle of a run, and a torn checkpoint write:
//     CheckpointCliKill.KillNineDuringVibrationThenResumeEqualsTheUninterruptedRun,
//     CheckpointCliTornWrite.SkipsTheTornNewestAndIgnoresTheTemporary;
//   - SIGTERM and SIGINT in each stage: CheckpointCliSignal.*.
//
// The tests run as root on CI, where permissions stop nothing: a directory
// chmod 0555 is still writable. "Not writable" is therefore tested with what
// does stop root: a path below a regular file (mkdir fails with ENOTDIR) and
// a read-only bind mount (EROFS) in a private mount namespace (unshare -m);
// chmod is tested only when the tests do not run as root. A full disk is a
// per-file size limit (RLIMIT_FSIZE with SIGXFSZ ignored, so writes fail
// with EFBIG instead of killing the process) and a small tmpfs (ENOSPC), also
// in a private mount namespace. The mount tests skip, saying why, where
// unshare or mount is not permitted.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <regex>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "h5_contents.hpp"

namespace {

using namespace vt_cli_test;

constexpr double kRunSeconds = 300.0;  // bound on one run (sanitizer builds are slow)

// ---------------------------------------------------------------------------
// Running a process with a file size limit, or any program (unshare).

struct Limits {
  std::int64_t file_size_bytes = -1;  // RLIMIT_FSIZE; -1: unchanged
};

// Runs `argv` (argv[0] a path) with stdout/stderr captured in `dir`, the
// environment, SIGXFSZ ignored and the limits
// set in the child, waiting at most `seconds` (then SIGKILL, timed_out).
CliResult run_program(const ScratchDir& dir, const std::vector<std::string>& argv_text,
                      const Limits& limits = {}, double seconds = kRunSeconds) {
  const std::string out_path = dir.file(next_capture_name("stdout"));
  const std::string err_path = dir.file(next_capture_name("stderr"));
  std::vector<std::string> args = argv_text;
  std::vector<std::string> env_text;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) env_text.emplace_back(*e);
  std::vector<char*> argv, envp;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (std::string& e : env_text) envp.push_back(e.data());
  envp.push_back(nullptr);
  const int in_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const int out_fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err_fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (in_fd < 0 || out_fd < 0 || err_fd < 0) throw std::runtime_error("cannot open capture files");
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    ::dup2(in_fd, 0);
    ::dup2(out_fd, 1);
    ::dup2(err_fd, 2);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    // Over the limit a write fails with EFBIG instead of raising SIGXFSZ.
    ::signal(SIGXFSZ, SIG_IGN);
    if (limits.file_size_bytes >= 0) {
      const rlimit limit{static_cast<rlim_t>(limits.file_size_bytes),
                         static_cast<rlim_t>(limits.file_size_bytes)};
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(126);
    }
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);
  }
  ::close(in_fd);
  ::close(out_fd);
  ::close(err_fd);
  if (pid < 0) throw std::runtime_error("fork failed");
  CliResult result;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      result.timed_out = true;
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  result.out = read_file(out_path);
  result.err = read_file(err_path);
  fs::remove(out_path);
  fs::remove(err_path);
  return result;
}

std::vector<std::string> small_run(const std::string& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{kCli, "run", kSmallConfig, "--out", out, "--quiet", "--threads", "1"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// How many times `part` occurs in `text`.
std::size_t occurrences(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + part.size())) ++n;
  return n;
}

// The path of a program on PATH-like fixed locations, or "".
std::string find_program(const std::string& name) {
  for (const char* dir : {"/usr/bin/", "/bin/", "/usr/sbin/", "/sbin/"})
    if (::access((std::string(dir) + name).c_str(), X_OK) == 0) return std::string(dir) + name;
  return "";
}

// Runs `script` under `sh -c` in a private mount namespace, so that its
// mounts vanish with it (nothing is left mounted if the test dies). The
// script exits 200 when a mount it needs is refused.
constexpr int kMountRefused = 200;
CliResult run_in_mount_namespace(const ScratchDir& dir, const std::string& script,
                                 const std::vector<std::string>& script_args) {
  std::vector<std::string> argv{find_program("unshare"), "-m", "--propagation", "private",
                                "/bin/sh", "-c", script, "sh"};
  argv.insert(argv.end(), script_args.begin(), script_args.end());
  return run_program(dir, argv);
}

// Why the mount-namespace tests cannot run here, or "" if they can.
std::string mount_namespace_unavailable(const ScratchDir& dir) {
  if (find_program("unshare").empty()) return "no unshare program";
  const std::string probe = dir.file("mount-probe");
  fs::create_directories(probe);
  const CliResult r = run_in_mount_namespace(
      dir, "mount -t tmpfs -o size=64k vt_probe \"$1\" || exit 200", {probe});
  if (r.code != 0) return "unshare -m / mount refused here (exit " + std::to_string(r.code) + "): " + r.err;
  return "";
}

// ---------------------------------------------------------------------------
// What a failed run leaves behind.

std::string regex_escape(const std::string& text) {
  std::string escaped;
  for (const char c : text) {
    if (std::strchr(".^$|()[]{}*+?\\", c) != nullptr) escaped += '\\';
    escaped += c;
  }
  return escaped;
}

// No temporary file of an atomic write is left behind anywhere in `out`.
void expect_no_temporaries(const fs::path& out) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(out, ec); !ec && it != fs::end(it); it.increment(ec))
    EXPECT_NE(it->path().extension(), ".tmp") << "left behind: " << it->path();
}

// Every checkpoint in out/checkpoints passes `vibrotriax inspect` (header,
// checksum, HDF5, consistency); returns how many there are.
int expect_checkpoints_valid(const ScratchDir& scratch, const fs::path& out) {
  int count = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(out / "checkpoints", ec)) {
    if (entry.path().extension() != ".h5") continue;
    ++count;
    const CliResult r = run_cli_bounded(scratch, {"inspect", entry.path().string()}, 60);
    EXPECT_EQ(r.code, 0) << "a checkpoint left by the failed run is not valid: " << entry.path()
                         << "\n" << r;
  }
  return count;
}

// summary.json, where present, is valid JSON with status "failed" and the
// error; returns whether it is present.
bool expect_summary_failed_if_present(const fs::path& out, const std::string& error_part) {
  const fs::path path = out / "summary.json";
  if (!fs::exists(path)) return false;
  Json summary;
  EXPECT_NO_THROW(summary = read_json(path.string())) << read_file(path.string());
  EXPECT_EQ(summary.at("status").text, "failed");
  EXPECT_TRUE(summary.has("error"));
  if (summary.has("error")) {
    EXPECT_TRUE(contains(summary.at("error").text, error_part)) << summary.at("error").text;
  }
  return true;
}

std::vector<double> series_steps(const fs::path& out) {
  return read_series((out / "results.h5").string()).columns.at("step");
}

// The small config's default sample interval: ~20 samples per vibration
// period (run_outputs.cpp sample_interval), from the dt the run reports.
std::int64_t default_sample_every(const fs::path& out) {
  const double dt = read_json((out / "summary.json").string()).at("dt").number();
  return std::max<std::int64_t>(1, std::llround(1.0 / (20.0 * 125.0 * dt)));
}

// The steps a run samples up to and including `last`: 0, every, 2 every, ...
// and the last step of each stage that ended (from summary.json's stages).
std::vector<double> sample_steps_through(const fs::path& out, std::int64_t last) {
  const std::int64_t every = default_sample_every(out);
  std::vector<double> steps;
  for (std::int64_t s = 0; s <= last; s += every) steps.push_back(static_cast<double>(s));
  const Json summary = read_json((out / "summary.json").string());
  double stage_end = 0.0;
  for (const Json& stage : summary.at("stages").values) {
    stage_end += stage.at("steps").number();
    if (stage_end <= static_cast<double>(last)) steps.push_back(stage_end);
  }
  std::sort(steps.begin(), steps.end());
  steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
  return steps;
}

// ---------------------------------------------------------------------------
// 1. The output directory cannot be written.

TEST(FaultsCliUnwritable, OutputBelowARegularFileIsBadInputNamingThePath) {
  const ScratchDir scratch;
  const std::string file = scratch.file("a-file");
  write_file(file, "not a directory\n");
  const std::string out = file + "/out";
  const CliResult r = run_program(scratch, small_run(out));
  ASSERT_FALSE(r.timed_out) << r;
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "cannot create the output directory " + out)) << r;
  EXPECT_TRUE(contains(r.err, "Not a directory")) << r;
  EXPECT_EQ(read_file(file), "not a directory\n");
}

TEST(FaultsCliUnwritable, ChmodReadOnlyDirectoryWhenNotRoot) {
  const ScratchDir scratch;
  const fs::path locked = scratch.path() / "locked";
  fs::create_directories(locked);
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                              fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  const bool still_writable = ::access(locked.c_str(), W_OK) == 0;
  if (still_writable) {
    fs::permissions(locked, fs::perms::owner_all);
    GTEST_SKIP() << "running as root (euid " << ::geteuid()
                 << "): a chmod 0555 directory is still writable, so permissions cannot be "
                    "tested honestly; the read-only mount test covers the case";
  }
  const CliResult r = run_program(scratch, small_run((locked / "out").string()));
  // The locked directory itself, as an existing output directory.
  const CliResult existing = run_program(scratch, small_run(locked.string()));
  fs::permissions(locked, fs::perms::owner_all);
  ASSERT_FALSE(r.timed_out) << r;
  EXPECT_EQ(r.code, 2) << r;
  EXPECT_TRUE(contains(r.err, "cannot create the output directory")) << r;
  EXPECT_TRUE(contains(r.err, "Permission denied")) << r;
  EXPECT_EQ(existing.code, 2) << existing;
  EXPECT_TRUE(contains(existing.err, "cannot write into the output directory " + locked.string() +
                                         ": Permission denied"))
      << existing;
  EXPECT_TRUE(fs::is_empty(locked));
}

TEST(FaultsCliUnwritable, ReadOnlyMountRefusesANewAndAnExistingOutputDirectory) {
  const ScratchDir scratch;
  if (const std::string why = mount_namespace_unavailable(scratch); !why.empty()) GTEST_SKIP() << why;
  const fs::path ro = scratch.path() / "ro";
  fs::create_directories(ro / "existing");
  // Inside the namespace: bind the directory read-only onto itself, then run
  // once into a new directory below it and once into an existing empty one.
  const std::string script =
      "mount --bind \"$1\" \"$1\" && mount -o remount,bind,ro \"$1\" || exit 200\n"
      "touch \"$1/probe\" 2>/dev/null && exit 201\n"  // the mount must really be read-only
      "\"$2\" run \"$3\" --out \"$1/new\" --quiet --threads 1; echo \"new=$?\" >&2\n"
      "\"$2\" run \"$3\" --out \"$1/existing\" --quiet --threads 1; echo \"existing=$?\" >&2\n";
  const CliResult r = run_in_mount_namespace(scratch, script, {ro.string(), kCli, kSmallConfig});
  if (r.code == kMountRefused) GTEST_SKIP() << "a read-only bind mount is refused here: " << r.err;
  ASSERT_FALSE(r.timed_out) << r;
  ASSERT_NE(r.code, 201) << "the bind mount is not read-only\n" << r;
  ASSERT_EQ(r.code, 0) << r;
  // A new directory: mkdir fails, bad input before any step.
  EXPECT_TRUE(contains(r.err, "new=2")) << r;
  EXPECT_TRUE(contains(r.err, "cannot create the output directory " + (ro / "new").string())) << r;
  EXPECT_TRUE(contains(r.err, "Read-only file system")) << r;
  // An existing directory: bad input as well, found before any step, naming
  // the directory (not a failed run naming results.h5), and nothing written.
  EXPECT_TRUE(contains(r.err, "existing=2")) << r;
  EXPECT_TRUE(contains(r.err, "error: cannot write into the output directory " +
                                  (ro / "existing").string() + ": Read-only file system"))
      << r;
  EXPECT_FALSE(has_results(ro / "existing"));
  EXPECT_FALSE(fs::exists(ro / "new"));
}

// ---------------------------------------------------------------------------
// 2. The disk fills up.

// A checkpoint larger than the file size limit: its write must fail (before
// the fix in write_checkpoint, HDF5's deferred writes failed only at close,
// which nobody checked, and the truncated file was sealed with a valid
// checksum, renamed into place, and the run reported "completed"). The run
// stops at the first checkpoint over the limit with exit 1, names the file,
// leaves no temporary, keeps the earlier checkpoints valid, and results.h5
// and summary.json (both below the limit) are complete and readable.
TEST(FaultsCliDiskFull, CheckpointLargerThanTheFileSizeLimitFailsTheRunCleanly) {
  const ScratchDir scratch;
  const fs::path out = scratch.path() / "out";
  // 2500 spheres: a checkpoint is over 1.1 MB from the start (and grows with
  // the contacts); results.h5 stays at ~0.5 MB (one 1024-row chunk per
  // column) for the first 1024 samples.
  Limits limits;
  limits.file_size_bytes = 1000 * 1024;
  const CliResult r = run_program(
      scratch,
      small_run(out.string(), {"--set", "particles.count=2500", "--set", "cell.size=0.35",
                               "--checkpoint-every", "100steps"}),
      limits);
  ASSERT_FALSE(r.timed_out) << r;
  ASSERT_EQ(r.signal, 0) << r;
  ASSERT_EQ(r.code, 1) << r;
  std::smatch match;
  const std::string err = r.err;
  const std::regex failed("error: (" + regex_escape((out / "checkpoints").string()) +
                          "/step-([0-9]{12})\\.h5)\\.tmp: cannot write");
  ASSERT_TRUE(std::regex_search(err, match, failed)) << r;
  const std::string checkpoint = match[1].str();
  const std::int64_t step = std::stoll(match[2].str());
  EXPECT_TRUE(contains(err, "File too large")) << r;
  expect_no_temporaries(out);
  EXPECT_FALSE(fs::exists(checkpoint));
  EXPECT_EQ(expect_checkpoints_valid(scratch, out), std::min<std::int64_t>(step / 100 - 1, 3));
  ASSERT_TRUE(expect_summary_failed_if_present(out, checkpoint))
      << "summary.json is small enough to be written";
  EXPECT_EQ(series_steps(out), sample_steps_through(out, step));
}

// results.h5 outgrows the limit (one sample per step: a new chunk of every
// column is allocated every 1024 steps) after several checkpoints were
// written. Exit 1
// naming results.h5, no crash (HDF5 1.10 used to crash at exit closing the
// file a second time: SIGSEGV in H5_term_library; the CLI now disables
// HDF5's exit handler), no temporary left, and every checkpoint written
// before is valid and can be continued with `run --from-checkpoint`.
// What is not guaranteed: results.h5 itself (HDF5 1.10 files are not
// crash-consistent: after a failed metadata flush the file does not open),
// and summary.json (on a full disk it may not fit either), so a summary is
// checked only if present.
TEST(FaultsCliDiskFull, ResultsFileOverTheLimitKeepsTheEarlierCheckpointsUsable) {
  const ScratchDir scratch;
  const fs::path out = scratch.path() / "out";
  Limits limits;
  limits.file_size_bytes = 1000 * 1024;
  const CliResult r = run_program(
      scratch, small_run(out.string(), {"--set", "output.sample_every=1", "--checkpoint-every",
                                        "1000steps", "--keep", "2"}),
      limits);
  ASSERT_FALSE(r.timed_out) << r;
  ASSERT_EQ(r.signal, 0) << r;
  ASSERT_EQ(r.code, 1) << r;
  // Whichever of the two results files (results.h5 and its journal, which
  // both grow with the samples) meets the limit first is named.
  const std::string results = (out / "results.").string();
  EXPECT_TRUE(contains(r.err, "error: " + results)) << r;
  EXPECT_TRUE(contains(r.err, "File too large")) << r;
  // Said once: not again by the series' destructor when it retries.
  EXPECT_EQ(occurrences(r.err, "File too large"), 1u) << r;
  expect_no_temporaries(out);
  expect_summary_failed_if_present(out, "results.");
  // Two periodic checkpoints (--keep 2) from before the fault, both valid.
  const int checkpoints = expect_checkpoints_valid(scratch, out);
  EXPECT_EQ(checkpoints, 2);
  fs::path newest;
  for (const auto& entry : fs::directory_iterator(out / "checkpoints"))
    if (entry.path().filename().string().starts_with("step-") && entry.path().filename() > newest.filename())
      newest = entry.path();
  ASSERT_FALSE(newest.empty()) << r;
  // ... and the state in it continues, into a new directory, without limit.
  const fs::path fork = scratch.path() / "fork";
  const CliResult resumed = run_cli_bounded(
      scratch, {"run", "--from-checkpoint", newest.string(), "--out", fork.string(), "--quiet",
                "--threads", "1"},
      kRunSeconds);
  EXPECT_EQ(resumed.code, 0) << resumed;
  EXPECT_EQ(read_json((fork / "summary.json").string()).at("status").text, "completed");
  // The full disk lost nothing: `resume` of the same directory, with room
  // again, finishes a results.h5 equal to an uninterrupted run's, dataset
  // by dataset (results.h5 may hold anything past the checkpoint: it is
  // rebuilt from the journal).
  const CliResult again = run_cli_bounded(
      scratch, {"resume", out.string(), "--quiet", "--threads", "1", "--checkpoint-every", "1000steps"},
      kRunSeconds);
  ASSERT_EQ(again.code, 0) << again;
  const fs::path whole = scratch.path() / "whole";
  const CliResult uninterrupted = run_program(
      scratch, small_run(whole.string(), {"--set", "output.sample_every=1", "--checkpoint-every",
                                          "1000steps", "--keep", "2"}));
  ASSERT_EQ(uninterrupted.code, 0) << uninterrupted;
  const H5Contents a = read_h5_contents((out / "results.h5").string());
  const H5Contents b = read_h5_contents((whole / "results.h5").string());
  EXPECT_EQ(a.shapes, b.shapes);
  for (const auto& [name, bytes] : b.bytes) EXPECT_TRUE(a.bytes.at(name) == bytes) << name;
}

// A small tmpfs fills up (ENOSPC: the whole file system, not one file).
// Whichever write meets the full disk, the run ends with exit 1 naming a
// file in the output directory and "No space left on device", leaves no
// temporary, and the checkpoints that are there are valid.
TEST(FaultsCliDiskFull, FullTmpfsEndsTheRunWithExitOneAndValidCheckpoints) {
  const ScratchDir scratch;
  if (const std::string why = mount_namespace_unavailable(scratch); !why.empty()) GTEST_SKIP() << why;
  const fs::path mount_point = scratch.path() / "disk";
  const fs::path copy = scratch.path() / "copy";
  fs::create_directories(mount_point);
  // 1.3 MB: results.h5 (0.5 MB) and a few checkpoints (0.22 MB each) fit, the
  // rest do not. The outputs are copied out before the namespace ends.
  const std::string script =
      "mount -t tmpfs -o size=1300k vt_full \"$1\" || exit 200\n"
      "\"$2\" run \"$3\" --out \"$1/out\" --quiet --threads 1 --checkpoint-every 1000steps "
      "--keep 5 2>\"$1/../run.err\"; code=$?\n"
      "df -k \"$1\" >&2; ls -l \"$1/out\" \"$1/out/checkpoints\" >&2\n"
      "cp -a \"$1/out\" \"$4\" || exit 202\n"
      "exit $code\n";
  const CliResult r =
      run_in_mount_namespace(scratch, script, {mount_point.string(), kCli, kSmallConfig, copy.string()});
  if (r.code == kMountRefused) GTEST_SKIP() << "tmpfs mount refused here: " << r.err;
  const std::string err = read_file(scratch.file("run.err"));
  ASSERT_FALSE(r.timed_out) << r;
  ASSERT_NE(r.code, 202) << "could not copy the outputs out of the tmpfs\n" << r;
  ASSERT_EQ(r.code, 1) << r << "\n--- vibrotriax stderr ---\n" << err;
  EXPECT_TRUE(contains(err, "error: " + (mount_point / "out").string())) << err;
  EXPECT_TRUE(contains(err, "No space left on device")) << err;
  expect_no_temporaries(copy);
  EXPECT_GE(expect_checkpoints_valid(scratch, copy), 1) << r;
  expect_summary_failed_if_present(copy, (mount_point / "out").string());
}

// ---------------------------------------------------------------------------
// 3. A NaN in one particle (the hidden --inject-nan STEP:ID).

struct NanCase {
  std::int64_t step;
  std::int64_t id;
  const char* phase;
};

class FaultsCliNan : public ::testing::TestWithParam<NanCase> {};

TEST_P(FaultsCliNan, IsCaughtAtTheNextStepNamingStepParticleAndQuantity) {
  const NanCase c = GetParam();
  const ScratchDir scratch;
  const fs::path out = scratch.path() / "out";
  const CliResult r = run_program(
      scratch, small_run(out.string(), {"--inject-nan", std::to_string(c.step) + ":" + std::to_string(c.id)}));
  ASSERT_FALSE(r.timed_out) << r;
  ASSERT_EQ(r.signal, 0) << r;
  ASSERT_EQ(r.code, 1) << r;
  // After step STEP the particle is NaN; the next step (index STEP, the one
  // from STEP to STEP + 1) stops before the contacts spread it.
  const std::string expected = "the run blew up at step " + std::to_string(c.step) +
                               ": particle " + std::to_string(c.id) + " has x = nan";
  EXPECT_TRUE(contains(r.err, "error: " + expected)) << r;
  EXPECT_TRUE(contains(r.err, out.string() + "/results.h5")) << "the message says where the samples are\n" << r;
  ASSERT_TRUE(expect_summary_failed_if_present(out, expected));
  const Json summary = read_json((out / "summary.json").string());
  EXPECT_EQ(summary.at("total_steps").number(), static_cast<double>(c.step));
  // Every sample up to the fault, and none after it.
  const SeriesData series = read_series((out / "results.h5").string());
  EXPECT_EQ(series.columns.at("step"), sample_steps_through(out, c.step));
  const std::vector<double>& phase = series.columns.at("phase");
  ASSERT_FALSE(phase.empty());
  EXPECT_EQ(phase.back(), std::string(c.phase) == "compaction" ? 1.0 : 2.0);
  // The periodic/stage checkpoints written before the fault are valid.
  expect_no_temporaries(out);
  expect_checkpoints_valid(scratch, out);
}

INSTANTIATE_TEST_SUITE_P(FaultsCli, FaultsCliNan,
                         ::testing::Values(NanCase{1234, 17, "compaction"},
                                           NanCase{10000, 199, "shear"}),
                         [](const ::testing::TestParamInfo<NanCase>& param_info) {
                           return std::string(param_info.param.phase) + "_step" +
                                  std::to_string(param_info.param.step);
                         });

// A fault that cannot happen (no such particle, a step before the first) is
// bad input: exit 2 naming it, before any step or file, never a run that
// silently injects nothing.
TEST(FaultsCliNanBadInput, UnknownParticleOrStepIsRefused) {
  const ScratchDir scratch;
  const struct {
    const char* spec;
    const char* expected;
  } cases[] = {{"100:5000", "--inject-nan 100:5000: no particle has id 5000 (the ids are 0 to 199)"},
               {"100:-1", "no particle has id -1"},
               {"0:3", "--inject-nan 0:3: STEP must be at least 1"}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.spec);
    const fs::path out = scratch.path() / "out";
    const CliResult r = run_program(scratch, small_run(out.string(), {"--inject-nan", c.spec}));
    ASSERT_FALSE(r.timed_out) << r;
    EXPECT_EQ(r.code, 2) << r;
    EXPECT_TRUE(contains(r.err, c.expected)) << r;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one error line\n" << r;
    EXPECT_FALSE(fs::exists(out / "results.h5")) << r;
    EXPECT_FALSE(fs::exists(out / "summary.json")) << r;
  }
}

// ---------------------------------------------------------------------------
// 4. A time step too large for the contact law.

// No dt fraction below 1 is unstable on its own with this material (0.99
// runs the small config to the end, with phi_A within 2 % of 0.5's): the
// undamped pair contact allows ~2.9 dt_cr. An explicit dashpot lowers the
// limit to (2 / omega)(sqrt(1 + z^2) - z) for the damping ratio z; at z = 2
// the leapfrog is stable at 0.5 dt_cr and unstable at 0.99 dt_cr. The
// blow-up must be caught and reported, not turn into a silently wrong run.
TEST(FaultsCliUnstable, LargeTimeStepWithStrongDampingBlowsUpAndIsReported) {
  const ScratchDir scratch;
  const fs::path out = scratch.path() / "out";
  const CliResult r = run_program(scratch, small_run(out.string(), {"--set", "integrator.dt_fraction=0.99",
                                                                    "--set", "particles.damping_ratio=2"}));
  ASSERT_FALSE(r.timed_out) << r;
  ASSERT_EQ(r.signal, 0) << r;
  ASSERT_EQ(r.code, 1) << r;
  std::smatch match;
  const std::string err = r.err;
  const std::regex blow_up(R"(error: the run blew up at step ([0-9]+): particle ([0-9]+) has (x|y|z|vx|vy|vz|wx|wy|wz|fx|fy|fz) = (\S+))");
  ASSERT_TRUE(std::regex_search(err, match, blow_up)) << r;
  const std::int64_t step = std::stoll(match[1].str());
  EXPECT_GT(step, 0);
  ASSERT_TRUE(expect_summary_failed_if_present(out, "blew up at step " + match[1].str()));
  const std::vector<double> steps = series_steps(out);
  ASSERT_FALSE(steps.empty());
  EXPECT_LE(steps.back(), static_cast<double>(step));
  EXPECT_EQ(steps, sample_steps_through(out, step));
}

TEST(FaultsCliUnstable, SameDampingAtHalfTheCriticalStepDoesNotBlowUp) {
  // The control of the test above: the same damping at dt = 0.5 dt_cr runs
  // through the step where 0.99 blew up (~500) and beyond; its compaction is
  // cut at 0.03 s (~1900 steps), which it reports as such.
  const ScratchDir scratch;
  const fs::path out = scratch.path() / "out";
  const CliResult r = run_program(scratch, small_run(out.string(), {"--set", "particles.damping_ratio=2",
                                                                    "--set", "compaction.max_time=0.03"}));
  ASSERT_FALSE(r.timed_out) << r;
  ASSERT_EQ(r.code, 1) << r;
  EXPECT_FALSE(contains(r.err, "blew up")) << r;
  EXPECT_TRUE(contains(r.err, "compaction did not converge within compaction.max_time")) << r;
  EXPECT_GT(read_json((out / "summary.json").string()).at("total_steps").number(), 1500.0);
}

}  // namespace
