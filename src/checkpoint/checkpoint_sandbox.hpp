// Checkpoints parsed in a sandboxed child process. A forged checkpoint can
// crash HDF5's parser or make it loop (HDF5 1.10.8: SIGSEGV in H5HG_read,
// absurd allocations in H5C_protect, endless loops in its metadata cache),
// and checkpoints travel between colleagues: so the process that uses a
// checkpoint never runs HDF5 on its bytes. It execs its own binary as
//   EXECUTABLE __read-checkpoint --seconds S --memory-bytes M -- FILE
// which verifies the sealed header and checksum (no HDF5), limits itself
// (address space M, CPU time S, no file to write, no core, few files),
// opens the file with HDF5, then installs a seccomp filter that kills it on
// any system call but reading that open file, managing memory and writing
// its answer (checkpoint_stream.hpp) to stdout. The parent reads the answer
// with a deadline, checks the state again, and turns every failure of the
// child into a CheckpointError naming the file. Internal.
#pragma once

#include <cstdint>
#include <string>

#include "checkpoint/detail/checkpoint_read.hpp"

namespace vt {

inline constexpr const char* kReadCheckpointCommand = "__read-checkpoint";

struct ReaderLimits {
  std::int64_t seconds = 0;       // the child's CPU time; the parent waits 2 s + 1 s
  std::int64_t memory_bytes = 0;  // the child's address space
};

// What reading a checkpoint of `file_bytes` bytes may take. The time:
// 10 s + 1 s per 10 MiB (a genuine read takes about 3 ms per MiB: checksum,
// HDF5, checks, stream), or VT_CHECKPOINT_READER_SECONDS if set (for tests
// and very slow disks). The memory: 256 MiB for the binary and its
// libraries (30 MiB of address space), HDF5's caches and the stack, plus 2
// bytes per byte of the file: the state in memory never takes more than the
// file does (every array is held as narrow as or narrower than it is
// stored, but the wall indices, int8 on disk, a few per particle), shared
// contact constants are expanded while reading (two of the >= 12 per-slot
// arrays) and one array at a time is converted from its stored type; the
// 10^6-sphere checkpoint (540 MB) reads within 256 MiB + 1.1x. A file whose
// datasets claim more (overlapping or inflated extents) is refused.
ReaderLimits reader_limits(std::int64_t file_bytes);

// The parent's side: runs `executable` as the reader of `path` and returns
// its validated answer. Every failure is a CheckpointError naming `path`:
// the child's own (corrupt, checksum mismatch, ...), a crash (by signal),
// the sandbox's verdict (SIGSYS), a limit (memory, CPU time, the deadline),
// a malformed answer.
VerifiedCheckpoint read_sandboxed(const std::string& executable, const std::string& path);

// The child's side, what the hidden command runs: answers on stdout and
// returns the exit code (0: answered, kReaderOutOfMemory: an allocation
// failed). Only for a fresh process: it closes inherited files and locks
// itself in for good.
inline constexpr int kReaderOutOfMemory = 3;
int serve_checkpoint_read(const std::string& path, const ReaderLimits& limits);

}  // namespace vt
