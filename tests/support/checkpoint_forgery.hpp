// Forged checkpoints for the robustness tests (test_robustness.cpp,
// test_forged_checkpoints_cli.cpp): reproducible randomness, mutations of
// bytes, the format's checksum to reseal a mutated body so that it reaches
// HDF5, where a file's datasets keep their values, and a small real
// checkpoint to start from.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "checkpoint/checkpoint.hpp"
#include "config/config.hpp"
#include "io/checksum.hpp"
#include "protocol/protocol.hpp"
#include "setup/specimen.hpp"

namespace vt_forgery {

// Reproducible randomness: SplitMix64 is fully specified (unlike the standard
// distributions), so the cases are the same on every platform and compiler.

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n); 0 when n == 0.
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
  bool chance(unsigned percent) { return below(100) < percent; }
  template <class T> const T& pick(const std::vector<T>& items) { return items[below(items.size())]; }

 private:
  std::uint64_t state_;
};

inline std::string random_bytes(Rng& rng, std::size_t n) {
  std::string bytes(n, '\0');
  for (char& c : bytes) c = static_cast<char>(rng.next() & 0xff);
  return bytes;
}

inline void flip_bits(Rng& rng, std::string& bytes, std::size_t from, std::size_t to, int flips) {
  if (to <= from) return;
  for (int k = 0; k < flips; ++k) {
    const std::size_t at = from + rng.below(to - from);
    bytes[at] = static_cast<char>(bytes[at] ^ (1u << rng.below(8)));
  }
}

inline constexpr std::size_t kHeaderBytes = 512;

// The checkpoint format's checksum of a body, to forge files that pass it:
// the library's own (test_checkpoint_cli.cpp checks it against an
// independent implementation of the format).
inline std::uint64_t checkpoint_checksum(const char* p, std::size_t n) {
  vt::Checksum sum;
  sum.add(p, n);
  return sum.value();
}

// Rewrites the header with a correct checksum of the (mutated) body, as a
// file of `format` (2 reads fewer fields than the files' own 3).
inline void reseal(std::string& bytes, int format = 2) {
  if (bytes.size() < kHeaderBytes) return;
  char header[kHeaderBytes] = {};
  std::snprintf(header, sizeof header, "vibrotriax checkpoint\nformat %d\nchecksum %016llx\n",
                format,
                static_cast<unsigned long long>(checkpoint_checksum(bytes.data() + kHeaderBytes,
                                                                    bytes.size() - kHeaderBytes)));
  bytes.replace(0, kHeaderBytes, header, kHeaderBytes);
}

// Where a dataset's values sit in the file, from HDF5 itself.
struct RawData {
  std::string name;
  std::size_t offset = 0, bytes = 0, element = 0;
  bool integer = false;
};

inline std::vector<RawData> raw_datasets(const std::filesystem::path& file) {
  struct Visit {
    std::vector<RawData> found;
  } visit;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw std::runtime_error("cannot open " + file.string());
  auto callback = [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    const hid_t dataset = H5Dopen2(root, name, H5P_DEFAULT);
    const haddr_t offset = H5Dget_offset(dataset);
    const hsize_t bytes = H5Dget_storage_size(dataset);
    const hid_t type = H5Dget_type(dataset);
    if (offset != HADDR_UNDEF && bytes > 0)
      static_cast<Visit*>(data)->found.push_back(
          {name, static_cast<std::size_t>(offset), static_cast<std::size_t>(bytes),
           H5Tget_size(type), H5Tget_class(type) == H5T_INTEGER});
    H5Tclose(type);
    H5Dclose(dataset);
    return 0;
  };
  H5Ovisit(id, H5_INDEX_NAME, H5_ITER_INC, callback, &visit);
  H5Fclose(id);
  std::sort(visit.found.begin(), visit.found.end(),
            [](const RawData& a, const RawData& b) { return a.name < b.name; });
  return visit.found;
}

// A small real checkpoint: the test config with 40 spheres, saved mid-compaction.
inline std::string write_base_checkpoint(const std::filesystem::path& path) {
  const vt::Config config = vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/small.toml",
                                            {"particles.count=40", "cell.size=0.1"});
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  while (sim.step < 300) protocol.advance();
  vt::RunRecord record;
  record.stages.push_back({"compaction", 300, 300 * sim.dt, 0.1, {}});
  vt::write_checkpoint(path.string(), config, sim, protocol.state, record);
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace vt_forgery
