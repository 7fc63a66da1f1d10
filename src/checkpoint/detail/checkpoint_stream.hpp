// The third archive of the checkpoint schema (checkpoint_schema.hpp): a
// verified checkpoint as a plain binary stream, which the sandboxed reader
// (checkpoint_sandbox.hpp) writes to its parent through a pipe. Walked by the
// same visit_labels, visit_state and visit_neighbors as the HDF5 file, so the
// field list stays the schema's alone.
//
// The stream is a sequence of records, each
//   u8 name length, the name, u8 element type, u64 count, the payload
// (count elements, raw little-endian; a text is its bytes; a fill is one
// double standing for `count` copies, a per-slot array of shared constants).
// It opens with the record `answer` ("checkpoint" or "error"); a checkpoint
// follows with `header/format`, `header/checksum`, every field of the schema
// in its order and `end`; an error with `message`.
//
// Its reader trusts nothing: each record must carry the next name of the
// schema and its type, and no array may claim more bytes than the
// checkpoint file has (all of them together, neither), so a forged or
// garbled stream is refused before anything is allocated for it. Internal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "checkpoint/detail/checkpoint_read.hpp"

namespace vt {

// Where the stream goes, and where it comes from. read() delivers exactly
// n bytes or throws.
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual void write(const void* data, std::size_t n) = 0;
};

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual void read(void* data, std::size_t n) = 0;
};

// Every field of `v` as a reader holds it. Non-const only because the
// schema's walk is written for readers and writers alike; nothing changes
// (and the derived forces, which the file keeps for its readers, are not
// recomputed: the stream leaves them empty).
void write_checkpoint_stream(ByteSink& out, VerifiedCheckpoint& v);

// What the reader had to say instead: the CheckpointError's message.
void write_error_stream(ByteSink& out, const std::string& message);

// The longest error message the parent takes.
inline constexpr std::size_t kStreamMessageBytes = std::size_t{64} * 1024;

struct StreamAnswer {
  std::optional<VerifiedCheckpoint> checkpoint;  // or
  std::string error;  // the reader's message, control characters replaced
};

// Reads an answer about the checkpoint `path` of `file_bytes` bytes and runs
// the consistency checks on the state again (checked_checkpoint). A
// malformed stream throws CheckpointError naming `path`.
StreamAnswer read_checkpoint_stream(ByteSource& in, const std::string& path,
                                    std::int64_t file_bytes);

}  // namespace vt
