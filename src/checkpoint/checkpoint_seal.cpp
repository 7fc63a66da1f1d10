#include "checkpoint/detail/checkpoint_seal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "checkpoint/checkpoint.hpp"
#include "io/checksum.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kMagic = "vibrotriax checkpoint\n";

// Closes the file on every path out of a scope.
struct OpenFile {
  std::FILE* file;
  explicit OpenFile(std::FILE* f) : file(f) {}
  ~OpenFile() {
    if (file != nullptr) std::fclose(file);
  }
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
};

std::string checksum_after_header(std::FILE* file, const std::string& path) {
  Checksum hash;
  std::vector<char> buffer(1 << 20);
  if (std::fseek(file, static_cast<long>(kSealedHeaderBytes), SEEK_SET) != 0)
    throw CheckpointError(fmt::format("{}: not a checkpoint (too short)", path));
  while (const std::size_t n = std::fread(buffer.data(), 1, buffer.size(), file))
    hash.add(buffer.data(), n);
  return hash.hex();
}

// Fills in the header of a closed file written with the header bytes free.
void seal(const std::string& path) {
  const OpenFile f(std::fopen(path.c_str(), "r+b"));
  if (f.file == nullptr) throw std::runtime_error(path + ": cannot reopen the checkpoint to seal it");
  std::string header = fmt::format("{}format {}\nchecksum {}\n", kMagic, kCheckpointFormat,
                                   checksum_after_header(f.file, path));
  header.resize(kSealedHeaderBytes, '\0');
  const bool ok = std::fseek(f.file, 0, SEEK_SET) == 0 &&
                  std::fwrite(header.data(), 1, header.size(), f.file) == header.size() &&
                  std::fflush(f.file) == 0 && ::fsync(::fileno(f.file)) == 0;
  if (!ok) throw std::runtime_error(path + ": cannot write the checkpoint header");
}

void fsync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void write_sealed(const std::string& path,
                  const std::function<void(const std::string&)>& write_body) {
  const std::string temporary = path + ".tmp";
  try {
    write_body(temporary);
    seal(temporary);  // checksum of the closed file, and fsync
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);  // never leave a half-written file behind
    throw;
  }
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec)
    throw std::runtime_error(fmt::format("{}: cannot move the checkpoint into place: {}", path,
                                         ec.message()));
  fsync_path(fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path().string());
}

SealedHeader verify_sealed(const std::string& path) {
  const OpenFile f(std::fopen(path.c_str(), "rb"));
  if (f.file == nullptr)
    throw CheckpointError(fmt::format("{}: cannot read the checkpoint: {}", path,
                                      std::strerror(errno)));
  std::string header(kSealedHeaderBytes, '\0');
  const std::size_t got = std::fread(header.data(), 1, kSealedHeaderBytes, f.file);
  SealedHeader h;
  char sum[17] = {};
  if (got != kSealedHeaderBytes || !header.starts_with(kMagic) ||
      std::sscanf(header.c_str() + kMagic.size(), "format %ld\nchecksum %16s", &h.format, sum) != 2)
    throw CheckpointError(fmt::format("{}: not a vibrotriax checkpoint (no header)", path));
  h.checksum = sum;
  // The header's three lines, then zeros only: any other byte there is
  // damage (the checksum covers only what follows the header).
  const std::size_t lines_end = header.find('\n', header.find("checksum "));
  if (lines_end == std::string::npos ||
      header.find_first_not_of('\0', lines_end + 1) != std::string::npos)
    throw CheckpointError(fmt::format(
        "{}: corrupt checkpoint: its header has bytes after its checksum line", path));
  if (h.format < 1)
    throw CheckpointError(fmt::format("{}: not a vibrotriax checkpoint (format {})", path, h.format));
  if (h.format < kOldestCheckpointFormat)
    // Format 1's checksum missed some damage (see checksum.hpp); reading such
    // a file would trust it, so it is refused rather than half-checked.
    throw CheckpointError(fmt::format(
        "{}: checkpoint format {} was written by an older vibrotriax and is no longer read "
        "(this one, {}, reads formats {} to {}): resume it with the vibrotriax that wrote it, "
        "or rerun from the config",
        path, h.format, VIBROTRIAX_VERSION, kOldestCheckpointFormat, kCheckpointFormat));
  if (h.format > kCheckpointFormat)
    throw CheckpointError(fmt::format(
        "{}: checkpoint format {} is newer than this vibrotriax ({}) reads (format {}): "
        "resume it with a newer vibrotriax",
        path, h.format, VIBROTRIAX_VERSION, kCheckpointFormat));
  const std::string computed = checksum_after_header(f.file, path);
  if (computed != h.checksum)
    throw CheckpointError(fmt::format(
        "{}: corrupt checkpoint: checksum mismatch (stored {}, computed {}): the file is "
        "truncated or damaged",
        path, h.checksum, computed));
  return h;
}

}  // namespace vt
