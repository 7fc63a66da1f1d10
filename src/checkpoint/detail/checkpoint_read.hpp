// Reading a checkpoint in this process, in the steps that the sandboxed
// reader (checkpoint_sandbox.hpp) takes one at a time to set its limits in
// between: the sealed header first (verify_sealed, no HDF5), then the HDF5
// part opened, then read and checked. Internal.
#pragma once

#include <cstdint>
#include <string>

#include "checkpoint/checkpoint.hpp"
#include "checkpoint/detail/checkpoint_schema.hpp"
#include "checkpoint/detail/checkpoint_seal.hpp"
#include "io/hdf5_archive.hpp"

namespace vt {

// A checkpoint that passed every check, with what it says about itself.
struct VerifiedCheckpoint {
  Checkpoint checkpoint;
  Labels labels;
  SealedHeader header;
  std::int64_t file_bytes = 0;
};

// The HDF5 part of a sealed file, opened read-only. Throws CheckpointError.
h5::File open_checkpoint_file(const std::string& path);

// Reads every field of `file` (whose header is `header`, of `file_bytes`
// bytes) and checks them. No file is opened or stat'ed here.
VerifiedCheckpoint read_opened(const h5::File& file, const SealedHeader& header,
                               std::int64_t file_bytes);

// The three steps at once.
VerifiedCheckpoint read_verified(const std::string& path);

// What `vibrotriax inspect` prints.
CheckpointInfo describe(const VerifiedCheckpoint& v);

}  // namespace vt
