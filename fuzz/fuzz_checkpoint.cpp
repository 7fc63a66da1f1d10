// libFuzzer target: vt::read_checkpoint on a file holding the fuzz input must
// either succeed or throw vt::CheckpointError naming the file; anything else
// (another exception, a crash, a sanitizer report, a hang) is a bug.
//
// Mode byte (the input's first byte, not written):
//   even: the rest is written as it is and read in this process. Almost
//         every mutation then fails the checksum, which is what a damaged
//         file on disk looks like.
//   odd:  the rest is written and its header (the first 512 bytes) is
//         rewritten with a correct checksum of the body, so the HDF5 parser
//         and the consistency checks see the mutated data. This models a
//         deliberately forged file, not an accident: a checksum is no
//         signature. Read as the CLI reads it, through the sandboxed reader
//         (src/checkpoint/checkpoint_sandbox.hpp): the reader child may crash, loop or
//         be killed by its limits, which must end in a CheckpointError of
//         this process, never in a crash or a hang of it. The child is the
//         `vibrotriax` beside this binary, or VT_FUZZ_READER (e.g. the
//         Release build's, with its seccomp filter and memory limit, which a
//         sanitized child does without).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>

#include "checkpoint/checkpoint.hpp"
#include "io/checksum.hpp"

namespace {

constexpr std::size_t kHeaderBytes = 512;

// The checkpoint format's checksum of a body (the library's own), to forge
// files that pass it and reach the HDF5 reader.
std::uint64_t checkpoint_checksum(const std::uint8_t* p, std::size_t n) {
  vt::Checksum sum;
  sum.add(p, n);
  return sum.value();
}

const std::string& path() {
  static const std::string p = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr ? dir : "/tmp") + "/vt_fuzz_checkpoint_" +
           std::to_string(::getpid()) + ".h5";
  }();
  return p;
}

// Both are never destroyed: print_outcomes runs at exit, after the
// destructors of statics made later than its atexit registration.
const std::string& reader() {
  static const auto* r = new std::string([] {
    const char* given = std::getenv("VT_FUZZ_READER");
    if (given != nullptr && *given != '\0') return std::string(given);
    return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "vibrotriax").string();
  }());
  return *r;
}

// What became of the forged inputs, printed at exit.
std::map<std::string, long>& outcomes() {
  static auto* counts = new std::map<std::string, long>;
  return *counts;
}

std::string outcome_of(const char* message) {
  for (const char* what : {"crashed", "stopped by its sandbox", "exceeded its memory limit",
                           "did not finish", "answer is malformed"})
    if (std::strstr(message, what) != nullptr) return std::string("reader ") + what;
  return "refused";
}

void print_outcomes() {
  std::fprintf(stderr, "fuzz_checkpoint: forged inputs through the sandboxed reader %s:\n",
               reader().c_str());
  for (const auto& [what, n] : outcomes()) std::fprintf(stderr, "  %-36s %ld\n", what.c_str(), n);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::atexit(print_outcomes);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool reseal = (data[0] & 1) != 0;
  std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  if (reseal && bytes.size() >= kHeaderBytes) {
    char header[kHeaderBytes] = {};
    std::snprintf(header, sizeof header, "vibrotriax checkpoint\nformat 2\nchecksum %016llx\n",
                  static_cast<unsigned long long>(
                      checkpoint_checksum(reinterpret_cast<const std::uint8_t*>(bytes.data()) + kHeaderBytes,
                            bytes.size() - kHeaderBytes)));
    bytes.replace(0, kHeaderBytes, header, kHeaderBytes);
  }
  std::FILE* file = std::fopen(path().c_str(), "wb");
  if (file == nullptr) std::abort();
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file) != bytes.size()) std::abort();
  std::fclose(file);
  vt::use_checkpoint_reader(reseal ? reader() : "");
  try {
    const vt::Checkpoint c = vt::read_checkpoint(path());
    (void)c;
    if (reseal) ++outcomes()["read"];
  } catch (const vt::CheckpointError& e) {
    if (std::strstr(e.what(), path().c_str()) == nullptr) {
      std::fprintf(stderr, "fuzz_checkpoint: message does not name the file: %s\n", e.what());
      std::abort();
    }
    if (reseal) ++outcomes()[outcome_of(e.what())];
  }
  return 0;
}
