// The sealed file of a checkpoint: its first bytes (HDF5's user block, which
// HDF5 and h5py ignore) hold a text header with the format version and a
// checksum of every byte after it (io/checksum.hpp), so that a flip
// anywhere in the HDF5 part, data or metadata, is caught before HDF5 parses
// anything; and it is written atomically (temporary file, fsync, rename,
// fsync of the directory), so a crash at any moment leaves either the
// previous file or the complete new one. Internal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace vt {

inline constexpr std::size_t kSealedHeaderBytes = 512;

struct SealedHeader {
  std::int64_t format = 0;
  std::string checksum;  // 16 hex digits
};

// Writes `path`: write_body(temporary) creates the temporary file with the
// first kSealedHeaderBytes left to the header, which is then filled in.
// Nothing is left behind on a throw. Throws std::runtime_error on I/O failure.
void write_sealed(const std::string& path, const std::function<void(const std::string&)>& write_body);

// Reads and verifies the header: magic line, a format this build reads,
// the checksum. Throws CheckpointError naming the file and the reason.
SealedHeader verify_sealed(const std::string& path);

}  // namespace vt
