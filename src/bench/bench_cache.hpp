// The point-A state of `vibrotriax bench --workload reference`: prepared once
// from scratch (compaction and shear, ~6 s for the reference specimen) and
// cached as a checkpoint, or taken from a run's point-A checkpoint.
//
// The cache file is named by everything that decides whether it can stand
// for the state this binary would prepare: the config hash, the checkpoint
// format, the code version and the source revision (git describe at build
// time; "unknown" outside a checkout), since a change to the engine can move
// point A. It is not keyed by the build (SIMD, scalar, compiler): any build
// of the same source that reads the format continues the same state, so
// perf/run.sh's two builds time the very same point A. A file that does not
// load (torn, corrupt, another format, another config) is simply prepared
// again.
#pragma once

#include <string>

#include "checkpoint/checkpoint.hpp"
#include "config/config.hpp"
#include "engine/simulation.hpp"
#include "protocol/protocol.hpp"

namespace vt {

// The reference specimen at point A and the protocol state that continues it.
struct PointAState {
  Simulation sim;
  ProtocolState protocol;
};

// The state at the step where the shear stage ends at point A: a run's
// point-A checkpoint, or what run_to_point_a returns.
bool is_point_a(const ProtocolState& state);

// Compaction and monotonic shear of `config`'s specimen from scratch, up to the
// step at which the shear stage ends at point A. Throws std::runtime_error if
// the protocol ends first.
PointAState run_to_point_a(const Config& config);

// $XDG_CACHE_HOME/vibrotriax, else $HOME/.cache/vibrotriax (XDG base
// directory rules: a relative XDG_CACHE_HOME is ignored). Throws
// std::runtime_error when neither variable is usable.
std::string default_bench_cache_dir();

// DIR/point-A-<config hash>-v<code version>-f<checkpoint format>.h5
std::string point_a_cache_path(const std::string& dir, const Config& config);

// The cached point A of `config` in `path`. Returns false, with the reason in
// `why`, when there is no usable one: missing, unreadable, corrupt, another
// format, another config, or not a point-A state.
bool load_cached_point_a(const std::string& path, const Config& config, PointAState& state,
                         std::string& why);

// Writes `state` to `path` atomically (a unique temporary file in the same
// directory, then a rename), creating the directory. Concurrent writers of
// the same path leave one complete file. Throws std::runtime_error on I/O
// failure.
void write_point_a_cache(const std::string& path, const Config& config, const PointAState& state);

// The point-A checkpoint of `file_or_dir`: the file itself, or for a run
// directory (or its checkpoints/ directory) its checkpoints/point-A.h5.
// Throws std::invalid_argument naming the path when there is none.
std::string find_point_a_checkpoint(const std::string& file_or_dir);

}  // namespace vt
