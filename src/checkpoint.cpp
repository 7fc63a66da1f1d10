#include "vibrotriax/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cerrno>
#include <cstring>
#include <string_view>
#include <filesystem>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "hdf5_util.hpp"
#include "vibrotriax/checksum.hpp"
#include "vibrotriax/force_sum.hpp"

namespace vt {

using namespace hdf5;
namespace fs = std::filesystem;

namespace {

// The file starts with an HDF5 user block (ignored by HDF5 and h5py) that
// holds a text header: the format version and a checksum of every byte
// after it (vibrotriax/checksum.hpp). A flip anywhere in the HDF5 part,
// data or metadata, is caught before HDF5 parses anything. Format 2 is the
// format-1 layout with a stronger checksum.
constexpr std::size_t kHeaderBytes = 512;
constexpr std::string_view kMagic = "vibrotriax checkpoint\n";

std::string checksum_after_header(std::FILE* file, const std::string& path) {
  Checksum hash;
  std::vector<char> buffer(1 << 20);
  if (std::fseek(file, static_cast<long>(kHeaderBytes), SEEK_SET) != 0)
    throw CheckpointError(fmt::format("{}: not a checkpoint (too short)", path));
  while (const std::size_t n = std::fread(buffer.data(), 1, buffer.size(), file))
    hash.add(buffer.data(), n);
  return hash.hex();
}

// Fills in the header of a closed HDF5 file written with a user block.
void seal(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "r+b");
  if (file == nullptr) throw std::runtime_error(path + ": cannot reopen the checkpoint to seal it");
  std::string header = fmt::format("{}format {}\nchecksum {}\n", kMagic, kCheckpointFormat,
                                   checksum_after_header(file, path));
  header.resize(kHeaderBytes, '\0');
  const bool ok = std::fseek(file, 0, SEEK_SET) == 0 &&
                  std::fwrite(header.data(), 1, header.size(), file) == header.size() &&
                  std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0;
  std::fclose(file);
  if (!ok) throw std::runtime_error(path + ": cannot write the checkpoint header");
}

struct Header {
  std::int64_t format = 0;
  std::string checksum;
};

// Reads and verifies the header; throws CheckpointError with the reason.
Header verify_header(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr)
    throw CheckpointError(fmt::format("{}: cannot read the checkpoint: {}", path,
                                      std::strerror(errno)));
  std::string header(kHeaderBytes, '\0');
  const std::size_t got = std::fread(header.data(), 1, kHeaderBytes, file);
  Header h;
  char sum[17] = {};
  if (got != kHeaderBytes || !header.starts_with(kMagic) ||
      std::sscanf(header.c_str() + kMagic.size(), "format %ld\nchecksum %16s", &h.format, sum) != 2) {
    std::fclose(file);
    throw CheckpointError(fmt::format("{}: not a vibrotriax checkpoint (no header)", path));
  }
  h.checksum = sum;
  if (h.format < 1) {
    std::fclose(file);
    throw CheckpointError(fmt::format("{}: not a vibrotriax checkpoint (format {})", path, h.format));
  }
  if (h.format < kCheckpointFormat) {
    // Format 1's checksum missed some damage (see checksum.hpp); reading such
    // a file would trust it, so it is refused rather than half-checked.
    std::fclose(file);
    throw CheckpointError(fmt::format(
        "{}: checkpoint format {} was written by an older vibrotriax and is no longer read "
        "(this one, {}, reads format {}): resume it with the vibrotriax that wrote it, or "
        "rerun from the config",
        path, h.format, VIBROTRIAX_VERSION, kCheckpointFormat));
  }
  if (h.format > kCheckpointFormat) {
    std::fclose(file);
    throw CheckpointError(fmt::format(
        "{}: checkpoint format {} is newer than this vibrotriax ({}) reads (format {}): "
        "resume it with a newer vibrotriax",
        path, h.format, VIBROTRIAX_VERSION, kCheckpointFormat));
  }
  const std::string computed = checksum_after_header(file, path);
  std::fclose(file);
  if (computed != h.checksum)
    throw CheckpointError(fmt::format(
        "{}: corrupt checkpoint: checksum mismatch (stored {}, computed {}): the file is "
        "truncated or damaged",
        path, h.checksum, computed));
  return h;
}

template <class T> hid_t file_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_STD_I64LE;
  if constexpr (std::is_same_v<T, std::int32_t>) return H5T_STD_I32LE;
  if constexpr (std::is_same_v<T, std::int8_t>) return H5T_STD_I8LE;
}
template <class T> hid_t memory_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  if constexpr (std::is_same_v<T, std::int32_t>) return H5T_NATIVE_INT32;
  if constexpr (std::is_same_v<T, std::int8_t>) return H5T_NATIVE_INT8;
}

// Writes every field as a 1-D dataset (a scalar is one element), strings as
// root attributes, and hashes names and bytes in the order written.
class Writer {
 public:
  Writer(hid_t file, const std::string& path)
      : file_(file),
        lcpl_(check(H5Pcreate(H5P_LINK_CREATE), path, "cannot create properties")),
        path_(path) {
    check(H5Pset_create_intermediate_group(lcpl_, 1), path, "cannot create properties");
  }
  ~Writer() { H5Pclose(lcpl_); }

  template <class T, class A> void array(const std::string& name, const std::vector<T, A>& v) {
    write(name, v.data(), v.size());
  }
  template <class T, std::size_t N> void array(const std::string& name, const std::array<T, N>& v) {
    write(name, v.data(), N);
  }
  // Stored narrower than held in memory (the file keeps its format).
  template <class Stored, class T, class A>
  void array_as(const std::string& name, const std::vector<T, A>& v) {
    const std::vector<Stored> stored(v.begin(), v.end());
    write(name, stored.data(), stored.size());
  }
  // A per-slot array, or n copies of `shared` where the slots share it.
  template <class A>
  void per_slot(const std::string& name, const std::vector<double, A>& v, const double* shared,
                std::size_t n) {
    if (shared == nullptr) return array(name, v);
    // As the dataset's fill value, written as HDF5 allocates it: no copy in
    // memory (16 bytes per slot, the saving the sharing is for).
    const std::string operation = "cannot write '" + name + "'";
    Handle properties(check(H5Pcreate(H5P_DATASET_CREATE), path_, operation), H5Pclose);
    check(H5Pset_fill_value(properties.get(), memory_type<double>(), shared), path_, operation);
    check(H5Pset_alloc_time(properties.get(), H5D_ALLOC_TIME_EARLY), path_, operation);
    check(H5Pset_fill_time(properties.get(), H5D_FILL_TIME_ALLOC), path_, operation);
    create<double>(name, n, properties.get(), operation);
  }
  void value(const std::string& name, const double& v) { write(name, &v, 1); }
  void value(const std::string& name, const std::int64_t& v) { write(name, &v, 1); }
  void value(const std::string& name, const bool& v) {
    const std::int64_t i = v ? 1 : 0;
    write(name, &i, 1);
  }
  template <class E>
    requires std::is_enum_v<E>
  void value(const std::string& name, const E& v) {
    const auto i = static_cast<std::int64_t>(v);
    write(name, &i, 1);
  }
  void text(const std::string& name, const std::string& v) {
    write_string_attribute(file_, name, v, path_);
  }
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
  template <class T>
  Handle create(const std::string& name, std::size_t n, hid_t properties,
                const std::string& operation) {
    const hsize_t size = n;
    Handle space(check(H5Screate_simple(1, &size, nullptr), path_, operation), H5Sclose);
    return Handle(check(H5Dcreate2(file_, name.c_str(), file_type<T>(), space.get(), lcpl_,
                                   properties, H5P_DEFAULT),
                        path_, operation),
                  H5Dclose);
  }
  template <class T> void write(const std::string& name, const T* data, std::size_t n) {
    const std::string operation = "cannot write '" + name + "'";
    const Handle dataset = create<T>(name, n, H5P_DEFAULT, operation);
    if (n > 0)
      check(H5Dwrite(dataset.get(), memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path_,
            operation);
  }

  hid_t file_;
  hid_t lcpl_;
  std::string path_;
};

// The mirror of Writer: reads the same fields in the same order, checking
// each one's existence, type class and size, and hashes what it read.
class Reader {
 public:
  Reader(hid_t file, const std::string& path, std::int64_t file_bytes)
      : file_(file), path_(path), file_bytes_(file_bytes) {}

  template <class T, class A> void array(const std::string& name, std::vector<T, A>& v) {
    v.resize(extent<T>(name));
    read(name, v.data(), v.size());
  }
  template <class T, std::size_t N> void array(const std::string& name, std::array<T, N>& v) {
    if (extent<T>(name) != N) corrupt(fmt::format("'{}' must hold {} values", name, N));
    read(name, v.data(), N);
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
      v = read_root_string(name);
    } catch (const std::exception&) {
      corrupt(fmt::format("attribute '{}' is missing or unreadable", name));
    }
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
                        wall_seconds[k]});
      start = end + 1;
    }
  }
  [[noreturn]] void corrupt(const std::string& why) const {
    throw CheckpointError(fmt::format("{}: corrupt checkpoint: {}", path_, why));
  }

  std::string read_root_string(const std::string& name) const {
    Handle attribute(check(H5Aopen(file_, name.c_str(), H5P_DEFAULT), path_, "no " + name),
                     H5Aclose);
    Handle type = utf8_string_type();
    char* raw = nullptr;
    check(H5Aread(attribute.get(), type.get(), &raw), path_, "cannot read " + name);
    std::string value = raw != nullptr ? raw : "";
    H5free_memory(raw);
    return value;
  }

 private:
  template <class T> std::size_t extent(const std::string& name) {
    if (H5Lexists(file_, name.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      corrupt(fmt::format("'{}' is missing", name));
    }
    Handle dataset(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (dataset.get() < 0) corrupt(fmt::format("'{}' cannot be opened", name));
    Handle space(H5Dget_space(dataset.get()), H5Sclose);
    Handle type(H5Dget_type(dataset.get()), H5Tclose);
    if (space.get() < 0 || type.get() < 0 || H5Sget_simple_extent_ndims(space.get()) != 1 ||
        H5Tequal(type.get(), file_type<T>()) <= 0)
      corrupt(fmt::format("'{}' has the wrong shape or type", name));
    const hssize_t n = H5Sget_simple_extent_npoints(space.get());
    // An uncompressed dataset cannot hold more values than the file has
    // bytes: refuse before allocating for a forged or damaged size.
    if (n < 0 || static_cast<double>(n) * sizeof(T) > static_cast<double>(file_bytes_))
      corrupt(fmt::format("'{}' claims {} values, more than the file can hold", name, n));
    return static_cast<std::size_t>(n);
  }
  template <class T> void scalar(const std::string& name, T& v) {
    if (extent<T>(name) != 1) corrupt(fmt::format("'{}' must hold one value", name));
    read(name, &v, 1);
  }
  template <class T> void read(const std::string& name, T* data, std::size_t n) {
    Handle dataset(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (n > 0 && (dataset.get() < 0 || H5Dread(dataset.get(), memory_type<T>(), H5S_ALL, H5S_ALL,
                                               H5P_DEFAULT, data) < 0)) {
      H5Eclear2(H5E_DEFAULT);
      corrupt(fmt::format("'{}' cannot be read (truncated file?)", name));
    }
  }

  hid_t file_;
  std::string path_;
  std::int64_t file_bytes_;
};

// The particles' masses and moments of inertia. The particles do not store
// them (they follow from the radii and the config's density); the file keeps
// them for its readers, and reading checks them.
struct SphereMasses {
  AlignedVector<double> mass, inertia;
  static SphereMasses of(const Particles& p) {
    SphereMasses m;
    m.mass.reserve(p.size());
    m.inertia.reserve(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      m.mass.push_back(p.mass(i));
      m.inertia.push_back(p.inertia(i));
    }
    return m;
  }
};

// The one list of what a checkpoint holds, walked by both Writer and Reader
// so that the two can never disagree. S is Simulation or const Simulation,
// M SphereMasses or const SphereMasses.
template <class Archive, class S, class P, class R, class M>
void visit_state(Archive& ar, S& sim, P& st, R& rec, M& masses) {
  auto& p = sim.particles;
  ar.array("particles/x", p.x);
  ar.array("particles/y", p.y);
  ar.array("particles/z", p.z);
  ar.array("particles/vx", p.vx);
  ar.array("particles/vy", p.vy);
  ar.array("particles/vz", p.vz);
  ar.array("particles/wx", p.wx);
  ar.array("particles/wy", p.wy);
  ar.array("particles/wz", p.wz);
  // The last step's contact forces and torques: derived from the slots, so a
  // restart does not need them, but the file keeps them for its readers.
  // Written as summed now; on reading, the copy is dropped.
  ParticleForces forces;
  if constexpr (std::is_const_v<S>) forces = sum_forces(p, sim.pairs, sim.wall_contacts);
  ar.array("particles/fx", forces.fx);
  ar.array("particles/fy", forces.fy);
  ar.array("particles/fz", forces.fz);
  ar.array("particles/tx", forces.tx);
  ar.array("particles/ty", forces.ty);
  ar.array("particles/tz", forces.tz);
  ar.array("particles/radius", p.radius);
  ar.array("particles/mass", masses.mass);
  ar.array("particles/inertia", masses.inertia);
  ar.template array_as<std::int64_t>("particles/id", p.id);

  auto& pc = sim.pairs;
  ar.array("pairs/a", pc.a);
  ar.array("pairs/b", pc.b);
  ar.per_slot("pairs/kn", pc.kn, pc.alike ? &pc.alike->kn : nullptr, pc.size());
  ar.value("pairs/tangential_ratio", pc.tangential_ratio);
  ar.per_slot("pairs/cn", pc.cn, pc.alike ? &pc.alike->cn : nullptr, pc.size());
  ar.array("pairs/ftx", pc.ftx);
  ar.array("pairs/fty", pc.fty);
  ar.array("pairs/ftz", pc.ftz);
  ar.array("pairs/overlap", pc.overlap);
  ar.array("pairs/fx", pc.fx);
  ar.array("pairs/fy", pc.fy);
  ar.array("pairs/fz", pc.fz);
  ar.array("pairs/mx", pc.mx);
  ar.array("pairs/my", pc.my);
  ar.array("pairs/mz", pc.mz);
  ar.array("pairs/a_begin", pc.a_begin);
  ar.array("pairs/b_begin", pc.b_begin);
  ar.array("pairs/b_slot", pc.b_slot);

  auto& wc = sim.wall_contacts;
  ar.array("wall_contacts/particle", wc.particle);
  ar.template array_as<std::int8_t>("wall_contacts/wall", wc.wall);
  ar.per_slot("wall_contacts/kn", wc.kn, wc.alike ? &wc.alike->kn : nullptr, wc.size());
  ar.value("wall_contacts/tangential_ratio", wc.tangential_ratio);
  ar.per_slot("wall_contacts/cn", wc.cn, wc.alike ? &wc.alike->cn : nullptr, wc.size());
  ar.array("wall_contacts/ftx", wc.ftx);
  ar.array("wall_contacts/fty", wc.fty);
  ar.array("wall_contacts/ftz", wc.ftz);
  ar.array("wall_contacts/overlap", wc.overlap);
  ar.array("wall_contacts/normal_force", wc.normal_force);
  ar.array("wall_contacts/fx", wc.fx);
  ar.array("wall_contacts/fy", wc.fy);
  ar.array("wall_contacts/fz", wc.fz);
  ar.array("wall_contacts/mx", wc.mx);
  ar.array("wall_contacts/my", wc.my);
  ar.array("wall_contacts/mz", wc.mz);
  ar.array("wall_contacts/particle_begin", wc.particle_begin);

  for (int w = 0; w < 6; ++w) {
    auto& wall = sim.cell.wall(w);
    const std::string g = fmt::format("walls/{}/", w);
    ar.value(g + "mode", wall.mode);
    ar.value(g + "position", wall.position);
    ar.value(g + "velocity", wall.velocity);
    ar.value(g + "normal_force", wall.normal_force);
    ar.value(g + "stiffness", wall.stiffness);
    ar.value(g + "damping", wall.damping);
    ar.value(g + "translation", wall.translation);
  }

  ar.value("simulation/young", sim.material.young);
  ar.value("simulation/tangential_ratio", sim.material.tangential_ratio);
  ar.value("simulation/damping_ratio", sim.material.damping_ratio);
  ar.value("simulation/wall_young", sim.material.wall_young);
  ar.value("simulation/servo_stress_damping", sim.servo.stress_damping);
  ar.value("simulation/servo_memory", sim.servo.memory);
  ar.value("simulation/servo_max_velocity", sim.servo.max_velocity);
  ar.value("simulation/servo_count_dashpots", sim.servo.count_dashpots);
  ar.value("simulation/dt", sim.dt);
  ar.value("simulation/local_damping", sim.local_damping);
  ar.value("simulation/friction", sim.friction);
  ar.value("simulation/wall_friction", sim.wall_friction);
  ar.array("simulation/target_stress", sim.target_stress);
  ar.array("simulation/strain_increment", sim.strain_increment);
  ar.value("simulation/strain_lag", sim.strain_lag);
  ar.value("simulation/step", sim.step);

  ar.value("protocol/phase", st.phase);
  ar.value("protocol/finished", st.finished);
  ar.value("protocol/past_point_a", st.past_point_a);
  ar.value("protocol/next_stage_pending", st.next_stage_pending);
  ar.value("protocol/phase_start_step", st.phase_start_step);
  ar.array("protocol/reference_length", st.reference_length);
  ar.value("protocol/compaction_stress_error", st.compaction_stress_error);
  ar.value("protocol/compaction_unbalanced", st.compaction_unbalanced);
  ar.value("protocol/sigma_z_a", st.sigma_z_a);
  ar.value("protocol/eps_v_a", st.eps_v_a);
  ar.value("protocol/eps_z_a", st.eps_z_a);
  ar.value("protocol/window_sum", st.window_sum);
  ar.value("protocol/window_steps", st.window_steps);
  ar.value("protocol/lateral_sum", st.lateral_sum);
  ar.value("protocol/lateral_steps", st.lateral_steps);
  ar.value("protocol/lateral_mean_shear", st.lateral_mean_shear);

  ar.stages(rec.stages);
  ar.value("run/stage_first_step", rec.stage_first_step);
  ar.value("run/stage_wall_seconds", rec.stage_wall_seconds);
  ar.value("run/wall_seconds", rec.wall_seconds);
  ar.value("run/series_rows", rec.series_rows);
}

// The neighbour list's private state goes through a plain struct.
struct NeighborState {
  double skin = 0.0;
  std::int64_t reorder_every = 0;
  NeighborList::LastBuild last;
};

template <class Archive, class N> void visit_neighbors(Archive& ar, N& n) {
  ar.value("neighbors/skin", n.skin);
  ar.value("neighbors/reorder_every", n.reorder_every);
  ar.template array_as<double>("neighbors/x", n.last.x);
  ar.template array_as<double>("neighbors/y", n.last.y);
  ar.template array_as<double>("neighbors/z", n.last.z);
  ar.array("neighbors/walls", n.last.walls);
  ar.value("neighbors/builds", n.last.builds);
}

void check_phase_and_walls(const Checkpoint& c, const Reader& reader) {
  const auto phase = static_cast<std::int32_t>(c.protocol.phase);
  if (phase < 1 || phase > 3) reader.corrupt("unknown phase");
  for (const Wall& w : c.sim.cell.walls)
    if (static_cast<int>(w.mode) > 2) reader.corrupt("unknown wall mode");
}

// Everything that must agree for the state to be usable without crashing.
void check_consistency(const Checkpoint& c, const SphereMasses& masses, const Reader& reader) {
  const Particles& p = c.sim.particles;
  const std::size_t n = p.size();
  for (const auto* a : {&p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.radius,
                        &masses.mass, &masses.inertia})
    if (a->size() != n) reader.corrupt("particle arrays differ in length");
  if (p.id.size() != n) reader.corrupt("particle arrays differ in length");
  for (std::size_t i = 0; i < n; ++i)
    if (masses.mass[i] != p.mass(i) || masses.inertia[i] != p.inertia(i))
      reader.corrupt(fmt::format("particle {} has a mass or moment of inertia that its radius "
                                 "and the config's particles.density do not give",
                                 p.id[i]));
  if (static_cast<std::int64_t>(n) != c.config.particles.count && c.config.particles.initial_file.empty())
    reader.corrupt(fmt::format("{} particles, the stored config says {}", n,
                               c.config.particles.count));
  // Before the first step the neighbour list has never been built: no
  // slots, no index arrays, no reference positions; the first step builds
  // them all. That state (a checkpoint at step 0) is consistent too.
  const auto& last = c.sim.neighbors.last_build();
  const bool never_built = last.builds == 0 && last.x.empty() && last.y.empty() &&
                           last.z.empty() && c.sim.pairs.a.empty() &&
                           c.sim.pairs.a_begin.empty() && c.sim.pairs.b_begin.empty() &&
                           c.sim.wall_contacts.particle.empty() &&
                           c.sim.wall_contacts.particle_begin.empty();
  const PairContacts& pc = c.sim.pairs;
  const std::size_t m = pc.size();
  for (const auto* a : {&pc.kn, &pc.cn, &pc.ftx, &pc.fty, &pc.ftz, &pc.overlap,
                        &pc.fx, &pc.fy, &pc.fz, &pc.mx, &pc.my, &pc.mz})
    if (a->size() != m) reader.corrupt("pair arrays differ in length");
  if (pc.b.size() != m || pc.b_slot.size() != m)
    reader.corrupt("pair index arrays have the wrong length");
  if (!never_built && (pc.a_begin.size() != n + 1 || pc.b_begin.size() != n + 1))
    reader.corrupt("pair index arrays have the wrong length");
  for (std::size_t s = 0; s < m; ++s)
    if (pc.a[s] < 0 || pc.a[s] >= pc.b[s] || static_cast<std::size_t>(pc.b[s]) >= n ||
        pc.b_slot[s] < 0 || static_cast<std::size_t>(pc.b_slot[s]) >= m)
      reader.corrupt("a pair refers to a particle that does not exist");
  for (const auto* offsets : {&pc.a_begin, &pc.b_begin})
    for (std::size_t i = 0; i < n && !never_built; ++i)
      if ((*offsets)[i] > (*offsets)[i + 1] || (*offsets)[0] != 0 ||
          static_cast<std::size_t>((*offsets)[n]) != m)
        reader.corrupt("the pair index is not ordered");
  const WallContacts& wc = c.sim.wall_contacts;
  const std::size_t k = wc.size();
  for (const auto* a : {&wc.kn, &wc.cn, &wc.ftx, &wc.fty, &wc.ftz, &wc.overlap,
                        &wc.normal_force, &wc.fx, &wc.fy, &wc.fz, &wc.mx, &wc.my, &wc.mz})
    if (a->size() != k) reader.corrupt("wall contact arrays differ in length");
  if (wc.wall.size() != k ||
      (!never_built && (wc.particle_begin.size() != n + 1 || wc.particle_begin[0] != 0 ||
                        static_cast<std::size_t>(wc.particle_begin[n]) != k)))
    reader.corrupt("wall contact index arrays have the wrong length");
  for (std::size_t i = 0; i < n && !never_built; ++i)
    if (wc.particle_begin[i] > wc.particle_begin[i + 1])
      reader.corrupt("the wall contact index is not ordered");
  for (std::size_t s = 0; s < k; ++s)
    if (wc.particle[s] < 0 || static_cast<std::size_t>(wc.particle[s]) >= n || wc.wall[s] < 0 ||
        wc.wall[s] > 5)
      reader.corrupt("a wall contact refers to a particle or wall that does not exist");
  if (!never_built && (last.x.size() != n || last.y.size() != n || last.z.size() != n))
    reader.corrupt("neighbour reference positions have the wrong length");
  check_phase_and_walls(c, reader);
}

// Alike spheres' slots share their constants (contacts.hpp). The file holds
// them per slot, and every one must be the shared value.
void share_alike_constants(Checkpoint& c, const Reader& reader) {
  const auto share = [&](auto& contacts, const std::optional<AlikeConstants>& alike,
                         const char* what) {
    if (!alike) return;
    for (std::size_t s = 0; s < contacts.size(); ++s)
      if (contacts.kn[s] != alike->kn || contacts.cn[s] != alike->cn)
        reader.corrupt(fmt::format("{} slot {} has other contact constants than its spheres give",
                                   what, s));
    contacts.alike = alike;
    contacts.resize(contacts.size());  // frees the per-slot copies
  };
  share(c.sim.pairs, alike_pair_constants(c.sim.particles, c.sim.material), "pair");
  share(c.sim.wall_contacts, alike_wall_constants(c.sim.particles, c.sim.material), "wall");
}

void fsync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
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
  silence_hdf5_errors();
  const std::string temporary = path + ".tmp";
  try {
    Handle properties(check(H5Pcreate(H5P_FILE_CREATE), temporary, "cannot create properties"),
                      H5Pclose);
    check(H5Pset_userblock(properties.get(), kHeaderBytes), temporary, "cannot set user block");
    const Handle access = unsieved_file_access(temporary);
    {
      Handle file(check(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, properties.get(),
                                  access.get()),
                        temporary, "cannot create checkpoint"),
                  H5Fclose);
      Writer w(file.get(), temporary);
      // For people opening the file with h5py; the reader trusts the header.
      w.text("format", fmt::format("vibrotriax checkpoint, format {}", kCheckpointFormat));
      w.text("code_version", VIBROTRIAX_VERSION);
      w.text("units", "SI: m, s, kg, N, Pa, rad");
      w.text("config", to_toml(config));
      w.text("config_hash", config_hash(config));
      w.text("phase", phase_name(protocol.phase));
      const SphereMasses masses = SphereMasses::of(sim.particles);
      visit_state(w, sim, protocol, record, masses);
      const NeighborState neighbors{sim.neighbors.skin(), sim.neighbors.reorder_every(),
                                  sim.neighbors.last_build()};
      visit_neighbors(w, neighbors);
      // HDF5 caches most of the file and writes it at flush or close; a full
      // disk shows only there, and the Handle's close cannot report it.
      check(H5Fflush(file.get(), H5F_SCOPE_LOCAL), temporary, "cannot write checkpoint");
    }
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

namespace {

Checkpoint read_verified(const std::string& path, CheckpointInfo* info) {
  const Header header = verify_header(path);
  silence_hdf5_errors();
  const auto bytes = static_cast<std::int64_t>(fs::file_size(path));
  const Handle access = unsieved_file_access(path);
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, access.get());
  if (id < 0) {
    H5Eclear2(H5E_DEFAULT);
    throw CheckpointError(fmt::format("{}: cannot open the checkpoint as HDF5", path));
  }
  Handle file(id, H5Fclose);
  Reader r(file.get(), path, bytes);
  std::string kind, code_version, units, config_text, stored_hash, phase;
  r.text("format", kind);
  r.text("code_version", code_version);
  r.text("units", units);
  r.text("config", config_text);
  r.text("config_hash", stored_hash);
  r.text("phase", phase);

  Checkpoint c;
  SphereMasses masses;
  visit_state(r, c.sim, c.protocol, c.record, masses);
  NeighborState neighbors;
  visit_neighbors(r, neighbors);
  try {
    c.config = parse_saved_config(config_text, path + ":config");
  } catch (const ConfigError& e) {
    r.corrupt(fmt::format("its config is invalid: {}", e.what()));
  }
  if (config_hash(c.config) != stored_hash) r.corrupt("the config does not match its hash");
  c.sim.neighbors.restore(neighbors.skin, neighbors.reorder_every, std::move(neighbors.last));
  c.sim.particles.density = c.config.particles.density;
  check_consistency(c, masses, r);
  share_alike_constants(c, r);
  if (info != nullptr) {
    info->format_version = header.format;
    info->checksum = header.checksum;
    info->code_version = code_version;
    info->config_hash = stored_hash;
    info->phase = phase;
    info->file_bytes = bytes;
  }
  return c;
}

}  // namespace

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
