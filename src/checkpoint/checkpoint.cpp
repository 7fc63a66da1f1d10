#include "checkpoint/checkpoint.hpp"

#include <array>
#include <filesystem>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "checkpoint/checkpoint_sandbox.hpp"
#include "checkpoint/detail/checkpoint_checks.hpp"
#include "checkpoint/detail/checkpoint_read.hpp"
#include "checkpoint/detail/checkpoint_schema.hpp"
#include "checkpoint/detail/checkpoint_seal.hpp"
#include "config/test_program.hpp"
#include "io/checksum.hpp"
#include "io/hdf5_archive.hpp"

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
  // Fields only some states have (a law's): written where `present`, the
  // first of them named `name`.
  template <class Fields> void optional(const std::string&, bool present, Fields&& fields) {
    if (present) fields();
  }
  void require(bool, const char*) const {}
  void stages(const std::vector<StageRecord>& stages) { write_stages(*this, stages); }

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
    assign_stored(*this, name, stored, v);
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
  // Fields only some states have: read where the file has the first.
  template <class Fields> void optional(const std::string& name, bool, Fields&& fields) {
    if (file_.has(name)) fields();
  }
  void require(bool condition, const char* why) const {
    if (!condition) corrupt(why);
  }
  void stages(std::vector<StageRecord>& stages) { read_stages(*this, stages); }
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

}  // namespace

std::string config_hash(const Config& config) {
  const std::string text = to_toml(config);
  Checksum h;
  h.add(text.data(), text.size());
  return h.hex();
}

namespace {

// The stage a state is in, as `inspect` and `resume` name it: a test
// program's by its label ("vibration 2"), the reference's by its kind.
std::string stage_label(const Config& config, const ProtocolState& protocol) {
  if (config.stages.empty()) return stage_name(protocol.stage);
  return plan_program(config)[static_cast<std::size_t>(protocol.stage_index)].label;
}

}  // namespace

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
                        stage_label(config, protocol)};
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

h5::File open_checkpoint_file(const std::string& path) {
  try {
    return h5::File::open(path, false);
  } catch (const std::exception&) {
    throw CheckpointError(fmt::format("{}: cannot open the checkpoint as HDF5", path));
  }
}

VerifiedCheckpoint read_opened(const h5::File& file, const SealedHeader& header,
                               std::int64_t file_bytes) {
  Reader r(file, file_bytes, header.format);
  CheckpointParts parts = read_parts(r);
  VerifiedCheckpoint v{checked_checkpoint(parts, file.path()), std::move(parts.labels), header,
                       file_bytes};
  return v;
}

VerifiedCheckpoint read_verified(const std::string& path) {
  const SealedHeader header = verify_sealed(path);
  const auto bytes = static_cast<std::int64_t>(fs::file_size(path));
  return read_opened(open_checkpoint_file(path), header, bytes);
}

CheckpointInfo describe(const VerifiedCheckpoint& v) {
  const Checkpoint& c = v.checkpoint;
  CheckpointInfo info;
  info.format_version = v.header.format;
  info.checksum = v.header.checksum;
  info.code_version = v.labels.code_version;
  info.config_hash = v.labels.config_hash;
  info.stage = v.labels.phase;
  info.file_bytes = v.file_bytes;
  info.step = c.sim.step;
  info.time = static_cast<double>(c.sim.step) * c.sim.dt;
  info.particles = static_cast<std::int64_t>(c.sim.particles.size());
  info.pair_slots = static_cast<std::int64_t>(c.sim.pairs.size());
  info.wall_slots = static_cast<std::int64_t>(c.sim.wall_contacts.size());
  for (double u : c.sim.pairs.overlap) info.contacts += u > 0.0;
  return info;
}

namespace {

// The executable of the sandboxed reader; empty: read in this process.
std::string& reader_executable() {
  static std::string executable;
  return executable;
}

VerifiedCheckpoint read_through_reader(const std::string& path) {
  const std::string& executable = reader_executable();
  return executable.empty() ? read_verified(path) : read_sandboxed(executable, path);
}

}  // namespace

void use_checkpoint_reader(std::string executable) { reader_executable() = std::move(executable); }

Checkpoint read_checkpoint(const std::string& path) {
  return read_through_reader(path).checkpoint;
}

CheckpointInfo inspect_checkpoint(const std::string& path) {
  return describe(read_through_reader(path));
}

}  // namespace vt
