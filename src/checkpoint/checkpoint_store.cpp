#include "checkpoint/checkpoint_store.hpp"

#include <malloc.h>

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

namespace vt {

namespace fs = std::filesystem;

namespace {

// A checkpoint write allocates and frees about a megabyte of temporaries
// (HDF5's buffers, the serialised config). glibc keeps the freed pages, and
// with the run's own allocations in between the heap fragments: over 10^6
// steps the resident memory crept up ~1 % while the live heap stayed flat
// (heaptrack). Handing the free pages back after each write keeps it flat
// for week-long runs, at the cost of one trim per checkpoint.
void release_free_pages() { malloc_trim(0); }

// Deletes all but the newest `keep` periodic checkpoints in `dir`. The list
// names every step-*.h5 still there, so with a large --keep (the soak keeps
// them all) it grows with the run; it is freed here, before the trim, or
// the pages it took would stay resident until the next checkpoint.
void remove_old_periodic(const std::string& dir, int keep) {
  std::vector<fs::path> periodic;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with("step-") && name.ends_with(".h5")) periodic.push_back(entry.path());
  }
  std::sort(periodic.begin(), periodic.end());
  for (std::size_t k = 0; k + static_cast<std::size_t>(keep) < periodic.size(); ++k) fs::remove(periodic[k]);
}

}  // namespace

CheckpointStore::CheckpointStore(const std::string& run_dir, int keep)
    : dir_((fs::path(run_dir) / "checkpoints").string()), keep_(std::max(1, keep)) {
  fs::create_directories(dir_);
}

std::string CheckpointStore::save_periodic(const Config& config, const Simulation& sim,
                                           const ProtocolState& protocol,
                                           const RunRecord& record) {
  // Zero-padded, so that names sort by step.
  std::string path = (fs::path(dir_) / fmt::format("step-{:012}.h5", sim.step)).string();
  write_checkpoint(path, config, sim, protocol, record);
  remove_old_periodic(dir_, keep_);
  release_free_pages();
  return path;
}

std::string CheckpointStore::save_named(const std::string& name, const Config& config,
                                        const Simulation& sim, const ProtocolState& protocol,
                                        const RunRecord& record) {
  std::string path = (fs::path(dir_) / (name + ".h5")).string();
  write_checkpoint(path, config, sim, protocol, record);
  release_free_pages();
  return path;
}

std::string CheckpointStore::newest_valid(const std::string& run_dir,
                                          std::vector<std::string>& skipped) {
  const fs::path dir = fs::path(run_dir) / "checkpoints";
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw CheckpointError(fmt::format("{}: no checkpoints directory: nothing to resume", run_dir));
  std::string best;
  std::int64_t best_step = -1;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".h5") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    try {
      const std::int64_t step = read_checkpoint(file.string()).sim.step;
      if (step > best_step) {
        best_step = step;
        best = file.string();
      }
    } catch (const std::exception& e) {
      skipped.emplace_back(e.what());
    }
  }
  if (best.empty())
    throw CheckpointError(fmt::format("{}: no valid checkpoint to resume from", dir.string()));
  return best;
}

}  // namespace vt
