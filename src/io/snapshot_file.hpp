// Particle snapshots for ParaView: DIR/snapshots.h5 holds one group per frame
// (particles, the six walls as quads, optionally the contact network as
// lines), and the sidecar DIR/snapshots.xdmf describes them as Temporal
// collections of Uniform grids, so that ParaView opens the .xdmf as a time
// series. The XDMF is only an index: it is rebuilt from the HDF5 file.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/simulation.hpp"

namespace vt {

namespace h5 {
class File;
}

class SnapshotFile {
 public:
  // Creates (truncates) `h5_path` and its sidecar (same name, .xdmf).
  SnapshotFile(const std::string& h5_path, bool contacts);
  // Reopens after a restart from the state at `step`: frames written after
  // it (by the interrupted session) are dropped, so the series stays the one
  // an uninterrupted run writes.
  struct Reopen {};
  SnapshotFile(Reopen, const std::string& h5_path, bool contacts, std::int64_t step);
  ~SnapshotFile();  // closes the file and writes the complete XDMF
  SnapshotFile(const SnapshotFile&) = delete;
  SnapshotFile& operator=(const SnapshotFile&) = delete;

  // A frame of the current state, written to disk at once. A second call at
  // the same step (a stage end on a snapshot step) adds nothing.
  void write(const Simulation& sim);
  std::size_t frames() const { return frames_.size(); }

 private:
  struct Frame {
    std::string group;           // /frames/step-<step>
    std::int64_t step = 0;
    double time = 0.0;
    std::int64_t particles = 0;
    std::int64_t contacts = -1;  // -1: written without the contact network
  };
  // One Uniform grid of each collection for frame f, in the XDMF index.
  static std::string particles_grid(const std::string& h5_name, const Frame& f);
  static std::string walls_grid(const std::string& h5_name, const Frame& f);
  static std::string contacts_grid(const std::string& h5_name, const Frame& f);
  void write_xdmf();

  std::string h5_path_, xdmf_path_;
  bool contacts_;
  std::unique_ptr<h5::File> file_;
  std::vector<Frame> frames_;
  std::chrono::steady_clock::time_point last_xdmf_;
  // Set while writing the .xdmf has failed (and thrown to the caller, who
  // reports it): the destructor then retries without printing it again.
  bool xdmf_failed_ = false;
};

}  // namespace vt
