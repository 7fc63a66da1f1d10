// The directory of a sweep, shared by every task that runs one of its cases
// (a job array, `sweep --jobs`):
//
//   DIR/sweep-cases.csv      the case list, so that sweep-collect needs only DIR
//   DIR/seed-<s>/base/       the run the cases of seed s fork from: compaction and shear,
//                            then the shear past A (cases fork at point A), or
//                            the compaction alone (they fork at its end)
//   DIR/seed-<s>/base.lock   held (flock) by the task making that base
//   DIR/case-<k>/            a normal run directory
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "protocol/fork_points.hpp"
#include "study/sweep.hpp"

namespace vt {

std::string sweep_base_dir(const std::string& out, std::int64_t seed);   // DIR/seed-<s>/base
std::string sweep_case_dir(const std::string& out, int index);           // DIR/case-<k>
// DIR/seed-<s>/point-A-<the first 12 hex digits of the shear config's hash>
std::string sweep_point_a_dir(const std::string& out, std::int64_t seed, const Config& shear);
// The checkpoint of the base the cases fork from: .../checkpoints/point-A.h5,
// end-compaction.h5 or a test program's end-<stage>.h5
// (Sweep::fork_checkpoint); empty when they fork from nothing.
std::string sweep_fork_state(const Sweep& sweep, const std::string& out, std::int64_t seed);

// A CSV field, quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& text);

// DIR/sweep-cases.csv, written atomically by any number of tasks at once.
void write_case_list(const Sweep& sweep, const std::string& out);

struct CaseList {
  SweepForm vary = SweepForm::amplitude;  // as Sweep::vary (a list of an older version: A_v)
  std::vector<std::string> keys;    // the varied keys; none in a list of an older version
  std::string fork_point;           // where the cases fork (Sweep::fork_text)
  std::vector<SweepCase> cases;     // their values as the table shows them
};
// Throws std::runtime_error when DIR is not a sweep directory.
CaseList read_case_list(const std::string& out);

// Whether `dir`'s summary.json says completed.
bool run_completed(const std::string& dir);

// A run directory's config, as stored in its results.h5, must be `expected`:
// a sweep file changed under an existing DIR must not mix two sweeps
// (ConfigError naming the key). An unreadable or torn file is no conflict.
void check_same_config(const std::string& dir, const Config& expected);

// An exclusive flock on a file; released by the kernel when the holder
// exits, however it exits, so a killed task never leaves a stale lock.
class FileLock {
 public:
  // Acquired, or not (another process holds it). Throws when the file
  // system does not support locks.
  explicit FileLock(const std::string& path);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  bool held() const { return held_; }

 private:
  std::string path_;
  int fd_ = -1;
  bool held_ = false;
};

}  // namespace vt
