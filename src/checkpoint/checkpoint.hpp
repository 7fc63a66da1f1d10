// Checkpoints: the complete state of a run in one self-describing HDF5 file,
// written atomically (temporary file, fsync, rename) and protected by a
// checksum over the whole file, kept in a text header in HDF5's user block,
// so that a resumed run continues bit for bit or refuses clearly.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "config/config.hpp"
#include "engine/simulation.hpp"
#include "protocol/protocol.hpp"
#include "protocol/run_record.hpp"

namespace vt {

// Format 3 adds the energy ledger and the statistics of points A and B to
// format 2 (format 2 is still read: a run continued from it counts them
// from there on). Format 1, with a weaker checksum, is refused.
inline constexpr std::int64_t kCheckpointFormat = 3;
inline constexpr std::int64_t kOldestCheckpointFormat = 2;

// A checkpoint that cannot be used: unreadable, torn, corrupt, from a newer
// format. The message names the file and the reason.
struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Checkpoint {
  Config config;
  Simulation sim;
  ProtocolState protocol;
  RunRecord record;
};

// What `vibrotriax inspect` prints, read without loading the payload.
struct CheckpointInfo {
  std::int64_t format_version = 0;
  std::string code_version;
  std::string stage;
  std::int64_t step = 0;
  double time = 0.0;
  std::int64_t particles = 0;
  std::int64_t contacts = 0;        // touching sphere pairs
  std::int64_t pair_slots = 0;
  std::int64_t wall_slots = 0;
  std::string config_hash;
  std::string checksum;
  std::int64_t file_bytes = 0;
};

// Writes `path` atomically: a crash at any moment leaves either the previous
// file or the complete new one. Throws std::runtime_error on I/O failure.
void write_checkpoint(const std::string& path, const Config& config, const Simulation& sim,
                      const ProtocolState& protocol, const RunRecord& record);

// Reads and verifies (format version and checksum first, then array sizes
// and indices). Throws CheckpointError naming the file.
Checkpoint read_checkpoint(const std::string& path);

CheckpointInfo inspect_checkpoint(const std::string& path);

// Where read_checkpoint and inspect_checkpoint parse a file. A checkpoint
// may come from anyone, and a forged file can crash or hang HDF5's parser:
// with an executable set (the CLI sets its own, /proc/self/exe), they run
// `EXECUTABLE __read-checkpoint FILE` in a child process that can do
// nothing but read that file (seccomp, limits on memory and CPU time) and
// take its validated state from a pipe; a crash, a hang or an absurd
// allocation there is a CheckpointError naming the file. Empty (the
// default): they parse in this process, for callers that read their own
// files (the tests). Set it once, before any reading.
void use_checkpoint_reader(std::string executable);

// The Checksum (io/checksum.hpp) of the resolved config's TOML text,
// as 16 hex digits.
std::string config_hash(const Config& config);

}  // namespace vt
