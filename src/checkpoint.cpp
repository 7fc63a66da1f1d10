#include "vibrotriax/checkpoint.hpp"

#include <array>
#include <filesystem>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "checkpoint_checks.hpp"
#include "checkpoint_schema.hpp"
#include "checkpoint_seal.hpp"
#include "hdf5_archive.hpp"
#include "vibrotriax/checksum.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

// Writes every field of the schema as a 1-D dataset (a scalar is one
// element) and strings as root attributes.
class Writer {
 public:
  explicit Writer(const h5::File& file) : file_(file) {}

  template <class T, class A> void array(const std::string& name, const std::vector<T, A>& v) {
    file_.write(name, std::span<const T>(v.data(), v.size()));
  }
  template <class T, std::size_t N> void array(const std::string& name, const std::array<T, N>& v) {
    file_.write(name, std::span<const T>(v));
  }
  // Stored narrower (or wider) than held in memory: the file keeps its format.
  template <class Stored, class T, class A>
  void array_as(const std::string& name, const std::vector<T, A>& v) {
    const std::vector<Stored> stored(v.begin(), v.end());
    file_.write(name, stored);
  }
  // A per-slot array, or n copies of `shared` where the slots share it
  // (written as the fill value: no copy in memory).
  template <class A>
  void per_slot(const std::string& name, const std::vector<double, A>& v, const double* shared,
                std::size_t n) {
    if (shared == nullptr) return array(name, v);
    file_.write_filled(name, n, *shared);
  }
  void value(const std::string& name, const double& v) {
    file_.write(name, std::span<const double>(&v, 1));
  }
  void value(const std::string& name, const std::int64_t& v) {
    file_.write(name, std::span<const std::int64_t>(&v, 1));
  }
  void value(const std::string& name, const bool& v) { value(name, std::int64_t{v ? 1 : 0}); }
  template <class E>
    requires std::is_enum_v<E>
  void value(const std::string& name, const E& v) {
    value(name, static_cast<std::int64_t>(v));
  }
  void text(const std::string& name, const std::string& v) { file_.set_attribute(name, v); }
  // Writes every field of every format.
  template <class Fields> void since(std::int64_t, Fields&& fields) { fields(); }
  void require(bool, const char*) const {}
  void stages(const std::vector<StageRecord>& stages) {
    std::string names;
    std::vector<std::int64_t> steps;
    std::vector<double> sim_seconds, wall_seconds;
    for (const StageRecord& s : stages) {
      names += s.name + "\n";
      steps.push_back(s.steps);
      sim_seconds.push_back(s.sim_seconds);
      wall_seconds.push_back(s.wall_seconds);
    }
    text("run.stage_names", names);
    array("run/stages/steps", steps);
    array("run/stages/sim_seconds", sim_seconds);
    array("run/stages/wall_seconds", wall_seconds);
  }

 private:
  const h5::File& file_;
};

// The mirror of Writer: reads the same fields in the same order, checking
// each one's existence, rank, exact type and size before reading it.
class Reader {
 public:
  Reader(const h5::File& file, std::int64_t file_bytes, std::int64_t format)
      : file_(file), file_bytes_(file_bytes), format_(format) {}

  template <class T, class A> void array(const std::string& name, std::vector<T, A>& v) {
    v.resize(extent<T>(name));
    read(name, std::span<T>(v.data(), v.size()));
  }
  template <class T, std::size_t N> void array(const std::string& name, std::array<T, N>& v) {
    if (extent<T>(name) != N) corrupt(fmt::format("'{}' must hold {} values", name, N));
    read(name, std::span<T>(v));
  }
  // Per slot in the file even where shared: share_alike_constants restores
  // the sharing.
  template <class A>
  void per_slot(const std::string& name, std::vector<double, A>& v, const double*, std::size_t) {
    array(name, v);
  }
  template <class Stored, class T, class A>
  void array_as(const std::string& name, std::vector<T, A>& v) {
    std::vector<Stored> stored;
    array(name, stored);
    // (Doubles read into floats round, as the floats were made.)
    if constexpr (std::is_integral_v<T>)
      for (const Stored value : stored)
        if (!std::in_range<T>(value)) corrupt(fmt::format("'{}' holds {}, out of range", name, value));
    v.assign(stored.begin(), stored.end());
  }
  void value(const std::string& name, double& v) { scalar(name, v); }
  void value(const std::string& name, std::int64_t& v) { scalar(name, v); }
  void value(const std::string& name, bool& v) {
    std::int64_t i = 0;
    scalar(name, i);
    v = i != 0;
  }
  template <class E>
    requires std::is_enum_v<E>
  void value(const std::string& name, E& v) {
    std::int64_t i = 0;
    scalar(name, i);
    v = static_cast<E>(i);
  }
  void text(const std::string& name, std::string& v) {
    try {
      v = file_.string_attribute(name);
    } catch (const std::exception&) {
      corrupt(fmt::format("attribute '{}' is missing or unreadable", name));
    }
  }
  // Fields added in `format`: read only from files of that format on.
  template <class Fields> void since(std::int64_t format, Fields&& fields) {
    if (format_ >= format) fields();
  }
  void require(bool condition, const char* why) const {
    if (!condition) corrupt(why);
  }
  void stages(std::vector<StageRecord>& stages) {
    std::string names;
    std::vector<std::int64_t> steps;
    std::vector<double> sim_seconds, wall_seconds;
    text("run.stage_names", names);
    array("run/stages/steps", steps);
    array("run/stages/sim_seconds", sim_seconds);
    array("run/stages/wall_seconds", wall_seconds);
    stages.clear();
    std::size_t start = 0;
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const std::size_t end = names.find('\n', start);
      if (end == std::string::npos || sim_seconds.size() != steps.size() ||
          wall_seconds.size() != steps.size())
        corrupt("the stage records are inconsistent");
      stages.push_back({names.substr(start, end - start), steps[k], sim_seconds[k],
                        wall_seconds[k], {}});
      start = end + 1;
    }
  }
  [[noreturn]] void corrupt(const std::string& why) const { vt::corrupt(file_.path(), why); }

 private:
  template <class T> std::size_t extent(const std::string& name) {
    if (!file_.has(name)) corrupt(fmt::format("'{}' is missing", name));
    std::vector<hsize_t> dims;
    bool typed = false;
    try {
      dims = file_.dims(name);
      typed = file_.stored_as<T>(name);
    } catch (const std::exception&) {
      corrupt(fmt::format("'{}' cannot be opened", name));
    }
    if (dims.size() != 1 || !typed) corrupt(fmt::format("'{}' has the wrong shape or type", name));
    // An uncompressed dataset cannot hold more values than the file has
    // bytes: refuse before allocating for a forged or damaged size.
    if (static_cast<double>(dims[0]) * sizeof(T) > static_cast<double>(file_bytes_))
      corrupt(fmt::format("'{}' claims {} values, more than the file can hold", name, dims[0]));
    return static_cast<std::size_t>(dims[0]);
  }
  template <class T> void scalar(const std::string& name, T& v) {
    if (extent<T>(name) != 1) corrupt(fmt::format("'{}' must hold one value", name));
    read(name, std::span<T>(&v, 1));
  }
  template <class T> void read(const std::string& name, std::span<T> out) {
    if (out.empty()) return;
    try {
      file_.read_into(name, out);
    } catch (const std::exception&) {
      corrupt(fmt::format("'{}' cannot be read (truncated file?)", name));
    }
  }

  const h5::File& file_;
  std::int64_t file_bytes_;
  std::int64_t format_;
};

// What a checkpoint says about itself, besides the state.
struct Labels {
  std::string kind, code_version, units, config, config_hash, phase;
};

template <class Archive, class L> void visit_labels(Archive& ar, L& labels) {
  // For people opening the file with h5py; the reader trusts the header.
  ar.text("format", labels.kind);
  ar.text("code_version", labels.code_version);
  ar.text("units", labels.units);
  ar.text("config", labels.config);
  ar.text("config_hash", labels.config_hash);
  ar.text("phase", labels.phase);
}

Checkpoint read_verified(const std::string& path, CheckpointInfo* info) {
  const SealedHeader header = verify_sealed(path);
  const auto bytes = static_cast<std::int64_t>(fs::file_size(path));
  const h5::File file = [&] {
    try {
      return h5::File::open(path, false);
    } catch (const std::exception&) {
      throw CheckpointError(fmt::format("{}: cannot open the checkpoint as HDF5", path));
    }
  }();
  Reader r(file, bytes, header.format);
  Labels labels;
  visit_labels(r, labels);

  Checkpoint c;
  SphereMasses masses;
  visit_state(r, c.sim, c.protocol, c.record, masses);
  NeighborState neighbors;
  visit_neighbors(r, neighbors);
  try {
    c.config = parse_saved_config(labels.config, path + ":config");
  } catch (const ConfigError& e) {
    r.corrupt(fmt::format("its config is invalid: {}", e.what()));
  }
  // The hash of the text as stored: a config written by an older version
  // lacks keys added since, which to_toml would now write.
  Checksum stored;
  stored.add(labels.config.data(), labels.config.size());
  if (stored.hex() != labels.config_hash) r.corrupt("the config does not match its hash");
  c.sim.neighbors.restore(neighbors.skin, neighbors.reorder_every, std::move(neighbors.last));
  c.sim.particles.density = c.config.particles.density;
  check_consistency(c, masses, path);
  share_alike_constants(c, path);
  // Sized as the engine keeps them (a format-2 file has no dashpot forces:
  // they start at zero).
  c.sim.pairs.resize(c.sim.pairs.size());
  c.sim.wall_contacts.resize(c.sim.wall_contacts.size());
  if (info != nullptr) {
    info->format_version = header.format;
    info->checksum = header.checksum;
    info->code_version = labels.code_version;
    info->config_hash = labels.config_hash;
    info->phase = labels.phase;
    info->file_bytes = bytes;
  }
  return c;
}

}  // namespace

std::string config_hash(const Config& config) {
  const std::string text = to_toml(config);
  Checksum h;
  h.add(text.data(), text.size());
  return h.hex();
}

void write_checkpoint(const std::string& path, const Config& config, const Simulation& sim,
                      const ProtocolState& protocol, const RunRecord& record) {
  write_sealed(path, [&](const std::string& temporary) {
    h5::File file = h5::File::create(temporary, {.user_block = kSealedHeaderBytes});
    Writer w(file);
    const Labels labels{fmt::format("vibrotriax checkpoint, format {}", kCheckpointFormat),
                        VIBROTRIAX_VERSION,
                        "SI: m, s, kg, N, Pa, rad",
                        to_toml(config),
                        config_hash(config),
                        phase_name(protocol.phase)};
    visit_labels(w, labels);
    const SphereMasses masses = SphereMasses::of(sim.particles);
    visit_state(w, sim, protocol, record, masses);
    const NeighborState neighbors{sim.neighbors.skin(), sim.neighbors.reorder_every(),
                                  sim.neighbors.last_build()};
    visit_neighbors(w, neighbors);
    // HDF5 caches most of the file and writes it at flush or close; a full
    // disk shows only there.
    file.flush();
    file.close();
  });
}

Checkpoint read_checkpoint(const std::string& path) { return read_verified(path, nullptr); }

CheckpointInfo inspect_checkpoint(const std::string& path) {
  CheckpointInfo info;
  const Checkpoint c = read_verified(path, &info);
  info.step = c.sim.step;
  info.time = static_cast<double>(c.sim.step) * c.sim.dt;
  info.particles = static_cast<std::int64_t>(c.sim.particles.size());
  info.pair_slots = static_cast<std::int64_t>(c.sim.pairs.size());
  info.wall_slots = static_cast<std::int64_t>(c.sim.wall_contacts.size());
  for (double u : c.sim.pairs.overlap) info.contacts += u > 0.0;
  return info;
}

}  // namespace vt
