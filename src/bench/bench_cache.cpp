#include "bench/bench_cache.hpp"

#include <unistd.h>

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "protocol/run_record.hpp"
#include "setup/specimen.hpp"
#include "vibrotriax/source_revision.hpp"

namespace vt {

namespace fs = std::filesystem;

bool is_point_a(const ProtocolState& state) {
  // Protocol::advance sets next_stage_pending at the step where a stage
  // ends; in the shear before point A, that stage is the shear to A.
  return state.stage == Stage::Shear && !state.past_point_a && state.next_stage_pending &&
         !state.finished;
}

PointAState run_to_point_a(const Config& config) {
  Simulation sim = build_simulation(config);
  Protocol protocol(config, sim);
  for (;;) {
    const bool shearing_to_a =
        protocol.state.stage == Stage::Shear && !protocol.state.past_point_a;
    if (protocol.advance() && shearing_to_a) break;
    if (protocol.finished()) throw std::runtime_error("the protocol finished before point A");
  }
  ProtocolState state = protocol.state;
  return {std::move(sim), state};
}

std::string default_bench_cache_dir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg != nullptr && fs::path(xdg).is_absolute())
    return (fs::path(xdg) / "vibrotriax").string();
  const char* home = std::getenv("HOME");
  if (home != nullptr && *home != '\0') return (fs::path(home) / ".cache" / "vibrotriax").string();
  throw std::runtime_error(
      "no cache directory: neither XDG_CACHE_HOME nor HOME is set (give one with --cache DIR)");
}

std::string point_a_cache_path(const std::string& dir, const Config& config) {
  return (fs::path(dir) / fmt::format("point-A-{}-v{}-{}-f{}.h5", config_hash(config),
                                      VIBROTRIAX_VERSION, VIBROTRIAX_SOURCE_REVISION,
                                      kCheckpointFormat))
      .string();
}

bool load_cached_point_a(const std::string& path, const Config& config, PointAState& state,
                         std::string& why) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    why = path + ": not cached yet";
    return false;
  }
  try {
    Checkpoint c = read_checkpoint(path);
    if (config_hash(c.config) != config_hash(config)) {
      why = fmt::format("{}: made for another config (hash {}, wanted {})", path,
                        config_hash(c.config), config_hash(config));
      return false;
    }
    if (!is_point_a(c.protocol)) {
      why = fmt::format("{}: not a point-A state ({} at step {})", path,
                        stage_name(c.protocol.stage), c.sim.step);
      return false;
    }
    state.sim = std::move(c.sim);
    state.protocol = c.protocol;
    return true;
  } catch (const std::exception& e) {  // CheckpointError, or anything HDF5 threw
    why = e.what();
    return false;
  }
}

void write_point_a_cache(const std::string& path, const Config& config, const PointAState& state) {
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  // write_checkpoint is atomic for its own path but always stages it in
  // PATH.tmp: a name of this process's own keeps two benches that fill the
  // cache at once from writing into the same temporary file.
  const std::string temporary = fmt::format("{}.{}.tmp", path, ::getpid());
  try {
    write_checkpoint(temporary, config, state.sim, state.protocol, RunRecord{});
    fs::rename(temporary, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

std::string find_point_a_checkpoint(const std::string& file_or_dir) {
  std::error_code ec;
  const fs::path p(file_or_dir);
  if (!fs::exists(p, ec)) throw std::invalid_argument(file_or_dir + ": no such file or directory");
  if (!fs::is_directory(p, ec)) return file_or_dir;
  for (const fs::path& candidate : {p / "checkpoints" / "point-A.h5", p / "point-A.h5"})
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
  throw std::invalid_argument(fmt::format(
      "{}: no point-A checkpoint (looked for {}): the run has not reached point A", file_or_dir,
      (p / "checkpoints" / "point-A.h5").string()));
}

}  // namespace vt
