#include "vibrotriax/snapshot_file.hpp"

#include "hdf5_util.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "vibrotriax/force_sum.hpp"
#include "vibrotriax/json_writer.hpp"

namespace vt {

using namespace hdf5;

namespace {

namespace fs = std::filesystem;

// Rewriting the whole XDMF after every frame is quadratic in the number of
// frames; a crash loses at most this much of the index (never the data, and
// a resume rebuilds the index from the HDF5 file).
constexpr double kXdmfRewriteSeconds = 2.0;

void write_dataset(hid_t group, const std::string& name, hid_t file_type, hid_t memory_type,
                   std::vector<hsize_t> dims, const void* data, const std::string& path) {
  const std::string operation = "cannot write snapshot dataset '" + name + "'";
  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), path,
                     operation),
               H5Sclose);
  Handle dataset(check(H5Dcreate2(group, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT, H5P_DEFAULT),
                       path, operation),
                 H5Dclose);
  check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path,
        operation);
}

void write_doubles(hid_t group, const std::string& name, const std::vector<double>& values,
                   hsize_t columns, const std::string& path) {
  const hsize_t rows = values.size() / columns;
  write_dataset(group, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                columns == 1 ? std::vector<hsize_t>{rows} : std::vector<hsize_t>{rows, columns},
                values.data(), path);
}

void write_ints(hid_t group, const std::string& name, const std::vector<std::int32_t>& values,
                hsize_t columns, const std::string& path) {
  const hsize_t rows = values.size() / columns;
  write_dataset(group, name, H5T_STD_I32LE, H5T_NATIVE_INT32,
                columns == 1 ? std::vector<hsize_t>{rows} : std::vector<hsize_t>{rows, columns},
                values.data(), path);
}

template <class Attribute>
void write_scalar_attribute(hid_t object, const char* name, hid_t file_type, hid_t memory_type,
                            const Attribute& value, const std::string& path) {
  const std::string operation = std::string("cannot write attribute '") + name + "'";
  Handle space(check(H5Screate(H5S_SCALAR), path, operation), H5Sclose);
  Handle attribute(
      check(H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), path,
            operation),
      H5Aclose);
  check(H5Awrite(attribute.get(), memory_type, &value), path, operation);
}

template <class Attribute>
Attribute read_scalar_attribute(hid_t object, const char* name, hid_t memory_type,
                                const std::string& path) {
  const std::string operation = std::string("cannot read attribute '") + name + "'";
  Handle attribute(check(H5Aopen(object, name, H5P_DEFAULT), path, operation), H5Aclose);
  Attribute value{};
  check(H5Aread(attribute.get(), memory_type, &value), path, operation);
  return value;
}

// Rows of a dataset, or -1 when it does not exist.
std::int64_t rows_of(hid_t group, const std::string& name, const std::string& path) {
  if (H5Lexists(group, name.c_str(), H5P_DEFAULT) <= 0) return -1;
  Handle dataset(check(H5Dopen2(group, name.c_str(), H5P_DEFAULT), path, "cannot open " + name),
                 H5Dclose);
  Handle space(check(H5Dget_space(dataset.get()), path, "cannot read " + name), H5Sclose);
  hsize_t dims[2] = {0, 0};
  check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), path, "cannot read " + name);
  return static_cast<std::int64_t>(dims[0]);
}

std::string frame_group(std::int64_t step) { return fmt::format("/frames/step-{:012d}", step); }

// The Polyvertex connectivity 0 .. N-1, once per file: ParaView's XDMF reader
// makes cells only from explicit connectivity, and a grid of points without
// cells shows nothing (except through Glyph).
constexpr const char* kVertices = "/particle_vertices";

void write_vertices(hid_t file, std::size_t n, const std::string& path) {
  if (rows_of(file, kVertices, path) == static_cast<std::int64_t>(n)) return;
  if (H5Lexists(file, kVertices, H5P_DEFAULT) > 0)
    check(H5Ldelete(file, kVertices, H5P_DEFAULT), path, "cannot replace particle_vertices");
  std::vector<std::int32_t> vertices(n);
  for (std::size_t i = 0; i < n; ++i) vertices[i] = static_cast<std::int32_t>(i);
  write_ints(file, kVertices, vertices, 1, path);
}

// The particle and wall data of one frame, in storage order.
void write_particles(hid_t frame, const Simulation& sim, const std::string& path) {
  const Particles& p = sim.particles;
  const std::size_t n = p.size();
  std::vector<double> position(3 * n), velocity(3 * n), spin(3 * n), force(3 * n), radius(n);
  std::vector<std::int32_t> id(n), coordination(n, 0);
  const ParticleForces forces = sum_forces(p, sim.pairs, sim.wall_contacts);
  for (std::size_t i = 0; i < n; ++i) {
    const std::array<double, 3> x{p.x[i], p.y[i], p.z[i]}, v{p.vx[i], p.vy[i], p.vz[i]},
        w{p.wx[i], p.wy[i], p.wz[i]}, f{forces.fx[i], forces.fy[i], forces.fz[i]};
    for (std::size_t k = 0; k < 3; ++k) {
      position[3 * i + k] = x[k];
      velocity[3 * i + k] = v[k];
      spin[3 * i + k] = w[k];
      force[3 * i + k] = f[k];
    }
    radius[i] = p.radius[i];
    id[i] = static_cast<std::int32_t>(p.id[i]);
  }
  // Sphere-sphere contacts only, like the series' coordination number.
  const PairContacts& pc = sim.pairs;
  for (std::size_t c = 0; c < pc.size(); ++c)
    if (pc.overlap[c] > 0.0) {
      ++coordination[static_cast<std::size_t>(pc.a[c])];
      ++coordination[static_cast<std::size_t>(pc.b[c])];
    }
  Handle group(check(H5Gcreate2(frame, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path,
                     "cannot create group 'particles'"),
               H5Gclose);
  write_doubles(group.get(), "position", position, 3, path);
  write_doubles(group.get(), "radius", radius, 1, path);
  write_doubles(group.get(), "velocity", velocity, 3, path);
  write_doubles(group.get(), "spin", spin, 3, path);
  write_doubles(group.get(), "force", force, 3, path);
  write_ints(group.get(), "coordination_number", coordination, 1, path);
  write_ints(group.get(), "id", id, 1, path);
}

// The cell's 8 corners (corner c has bit k set when it is on the high side
// of axis k) and each wall as the quad of the 4 corners on its side.
void write_walls(hid_t frame, const Cell& cell, const std::string& path) {
  std::vector<double> corners;  // x, y, z of corner 0, then of corner 1, ...
  corners.reserve(24);
  for (int c = 0; c < 8; ++c)
    for (int k = 0; k < 3; ++k) corners.push_back((c >> k & 1) ? cell.high(k) : cell.low(k));
  std::vector<std::int32_t> quads;
  std::vector<double> normal_force, stress;
  for (int w = 0; w < 6; ++w) {
    const int a = Cell::axis_of(w), b = (a + 1) % 3, c = (a + 2) % 3;
    const int side = Cell::is_high(w) ? 1 << a : 0;
    for (const auto& [in_b, in_c] : {std::pair{0, 0}, {1, 0}, {1, 1}, {0, 1}})
      quads.push_back(side | in_b << b | in_c << c);
    const Wall& wall = cell.walls[static_cast<std::size_t>(w)];
    normal_force.push_back(wall.normal_force);
    stress.push_back(wall.normal_force / cell.area(a));
  }
  Handle group(check(H5Gcreate2(frame, "walls", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path,
                     "cannot create group 'walls'"),
               H5Gclose);
  write_doubles(group.get(), "corners", corners, 3, path);
  write_ints(group.get(), "quads", quads, 4, path);
  write_doubles(group.get(), "normal_force", normal_force, 1, path);
  write_doubles(group.get(), "stress", stress, 1, path);
}

// Touching sphere pairs as lines between the particles' positions.
std::int64_t write_contacts(hid_t frame, const PairContacts& pc, const std::string& path) {
  std::vector<std::int32_t> pairs;
  std::vector<double> normal, tangential;
  for (std::size_t c = 0; c < pc.size(); ++c)
    if (pc.overlap[c] > 0.0) {
      pairs.push_back(pc.a[c]);
      pairs.push_back(pc.b[c]);
      normal.push_back(pc.normal_force_magnitude(c));
      tangential.push_back(
          std::sqrt(pc.ftx[c] * pc.ftx[c] + pc.fty[c] * pc.fty[c] + pc.ftz[c] * pc.ftz[c]));
    }
  Handle group(check(H5Gcreate2(frame, "contacts", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path,
                     "cannot create group 'contacts'"),
               H5Gclose);
  write_ints(group.get(), "pairs", pairs, 2, path);
  write_doubles(group.get(), "normal_force", normal, 1, path);
  write_doubles(group.get(), "tangential_force", tangential, 1, path);
  return static_cast<std::int64_t>(normal.size());
}

// One <DataItem> naming a dataset of the HDF5 file, relative to the XDMF.
std::string data_item(const std::string& h5_name, const std::string& dataset,
                      const std::string& dims, bool integer) {
  return fmt::format(
      "<DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{}:{}"
      "</DataItem>",
      dims, integer ? "Int" : "Float", integer ? 4 : 8, h5_name, dataset);
}

std::string attribute(const std::string& name, const char* type, const char* center,
                      const std::string& item) {
  return fmt::format(
      "      <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"{}\">\n        {}\n"
      "      </Attribute>\n",
      name, type, center, item);
}

}  // namespace

SnapshotFile::SnapshotFile(const std::string& h5_path, bool contacts)
    : h5_path_(h5_path),
      xdmf_path_(fs::path(h5_path).replace_extension(".xdmf").string()),
      contacts_(contacts) {
  silence_hdf5_errors();
  // Every frame's contact arrays have a new size: without the sieve buffer,
  // as for checkpoints (hdf5_util.hpp), a long run's memory does not creep.
  file_ = check(H5Fcreate(h5_path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT,
                          unsieved_file_access(h5_path_).get()),
                h5_path_, "cannot create file");
  Handle group(check(H5Gcreate2(file_, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     h5_path_, "cannot create group 'frames'"),
               H5Gclose);
  write_xdmf();
}

SnapshotFile::SnapshotFile(Reopen, const std::string& h5_path, bool contacts, std::int64_t step)
    : h5_path_(h5_path),
      xdmf_path_(fs::path(h5_path).replace_extension(".xdmf").string()),
      contacts_(contacts) {
  silence_hdf5_errors();
  file_ = check(H5Fopen(h5_path_.c_str(), H5F_ACC_RDWR, unsieved_file_access(h5_path_).get()),
                h5_path_, "cannot reopen the snapshots to continue them");
  try {
    Handle frames(check(H5Gopen2(file_, "frames", H5P_DEFAULT), h5_path_,
                        "cannot open group 'frames'"),
                  H5Gclose);
    H5G_info_t info;
    check(H5Gget_info(frames.get(), &info), h5_path_, "cannot list 'frames'");
    std::vector<std::string> names;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      char name[64] = {};
      check(H5Lget_name_by_idx(frames.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name,
                               sizeof name, H5P_DEFAULT),
            h5_path_, "cannot list 'frames'");
      names.emplace_back(name);
    }
    for (const std::string& name : names) {  // in step order: the names are zero-padded
      Handle group(check(H5Gopen2(frames.get(), name.c_str(), H5P_DEFAULT), h5_path_,
                         "cannot open frame " + name),
                   H5Gclose);
      Frame frame;
      frame.group = "/frames/" + name;
      frame.step = read_scalar_attribute<std::int64_t>(group.get(), "step", H5T_NATIVE_INT64,
                                                       h5_path_);
      if (frame.step > step) {
        check(H5Ldelete(frames.get(), name.c_str(), H5P_DEFAULT), h5_path_,
              "cannot drop frame " + name);
        continue;
      }
      frame.time = read_scalar_attribute<double>(group.get(), "time", H5T_NATIVE_DOUBLE,
                                                 h5_path_);
      frame.particles = rows_of(group.get(), "particles/radius", h5_path_);
      frame.contacts = rows_of(group.get(), "contacts/normal_force", h5_path_);
      frames_.push_back(frame);
    }
    check(H5Fflush(file_, H5F_SCOPE_LOCAL), h5_path_, "cannot flush file");
    write_xdmf();
  } catch (...) {
    close_file();
    throw;
  }
}

SnapshotFile::~SnapshotFile() {
  close_file();
  const bool already_reported = xdmf_failed_;
  try {
    write_xdmf();
  } catch (const std::exception& error) {
    if (!already_reported) std::fprintf(stderr, "vibrotriax: %s\n", error.what());
  }
}

void SnapshotFile::close_file() noexcept {
  if (file_ >= 0) H5Fclose(file_);
  file_ = -1;
}

void SnapshotFile::write(const Simulation& sim) {
  if (!frames_.empty() && frames_.back().step == sim.step) return;
  Frame frame;
  frame.group = frame_group(sim.step);
  frame.step = sim.step;
  frame.time = static_cast<double>(sim.step) * sim.dt;  // as the series' t
  frame.particles = static_cast<std::int64_t>(sim.particles.size());
  Handle group(check(H5Gcreate2(file_, frame.group.c_str(), H5P_DEFAULT, H5P_DEFAULT,
                                H5P_DEFAULT),
                     h5_path_, "cannot create group '" + frame.group + "'"),
               H5Gclose);
  write_scalar_attribute(group.get(), "step", H5T_STD_I64LE, H5T_NATIVE_INT64, frame.step,
                         h5_path_);
  write_scalar_attribute(group.get(), "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, frame.time,
                         h5_path_);
  write_vertices(file_, sim.particles.size(), h5_path_);
  write_particles(group.get(), sim, h5_path_);
  write_walls(group.get(), sim.cell, h5_path_);
  if (contacts_) frame.contacts = write_contacts(group.get(), sim.pairs, h5_path_);
  check(H5Fflush(file_, H5F_SCOPE_LOCAL), h5_path_, "cannot flush file");
  frames_.push_back(frame);
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_xdmf_).count() > kXdmfRewriteSeconds) write_xdmf();
}

void SnapshotFile::write_xdmf() {
  const std::string h5 = fs::path(h5_path_).filename().string();
  std::string particles, walls, contacts;
  for (const Frame& f : frames_) {
    const std::string open = fmt::format(
        "    <Grid Name=\"step {}\" GridType=\"Uniform\">\n      <Time Value=\"{}\"/>\n", f.step,
        f.time);
    const std::string n = std::to_string(f.particles);
    const std::string at = f.group + "/particles/";
    particles += open;
    particles += fmt::format(
        "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" "
        "NodesPerElement=\"1\">\n        {}\n      </Topology>\n"
        "      <Geometry GeometryType=\"XYZ\">\n        {}\n      </Geometry>\n",
        n, data_item(h5, kVertices, n, true), data_item(h5, at + "position", n + " 3", false));
    particles += attribute("radius", "Scalar", "Node", data_item(h5, at + "radius", n, false));
    for (const char* vector : {"velocity", "spin", "force"})
      particles += attribute(vector, "Vector", "Node",
                             data_item(h5, at + vector, n + " 3", false));
    for (const char* scalar : {"coordination_number", "id"})
      particles += attribute(scalar, "Scalar", "Node", data_item(h5, at + scalar, n, true));
    particles += "    </Grid>\n";

    const std::string wall_at = f.group + "/walls/";
    walls += open;
    walls += fmt::format(
        "      <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"6\">\n        {}\n"
        "      </Topology>\n      <Geometry GeometryType=\"XYZ\">\n        {}\n"
        "      </Geometry>\n",
        data_item(h5, wall_at + "quads", "6 4", true),
        data_item(h5, wall_at + "corners", "8 3", false));
    for (const char* scalar : {"normal_force", "stress"})
      walls += attribute(scalar, "Scalar", "Cell", data_item(h5, wall_at + scalar, "6", false));
    walls += "    </Grid>\n";

    // An empty topology is not valid XDMF: a frame without touching pairs
    // (the initial cloud) has no contacts grid.
    if (f.contacts > 0) {
      const std::string m = std::to_string(f.contacts);
      const std::string contact_at = f.group + "/contacts/";
      contacts += open;
      contacts += fmt::format(
          "      <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" "
          "NumberOfElements=\"{}\">\n        {}\n      </Topology>\n"
          "      <Geometry GeometryType=\"XYZ\">\n        {}\n      </Geometry>\n",
          m, data_item(h5, contact_at + "pairs", m + " 2", true),
          data_item(h5, at + "position", n + " 3", false));
      for (const char* scalar : {"normal_force", "tangential_force"})
        contacts += attribute(scalar, "Scalar", "Cell",
                              data_item(h5, contact_at + scalar, m, false));
      contacts += "    </Grid>\n";
    }
  }
  auto collection = [](const char* name, const std::string& grids) {
    return fmt::format(
        "  <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n{}  </Grid>\n",
        name, grids);
  };
  std::string text = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n";
  text += collection("particles", particles);
  text += collection("walls", walls);
  if (!contacts.empty()) text += collection("contacts", contacts);
  text += " </Domain>\n</Xdmf>\n";
  xdmf_failed_ = true;  // until the write below gets through
  write_file_atomically(xdmf_path_, text);
  xdmf_failed_ = false;
  last_xdmf_ = std::chrono::steady_clock::now();
}

}  // namespace vt
