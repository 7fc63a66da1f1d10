#include "io/snapshot_file.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/force_sum.hpp"
#include "io/atomic_file.hpp"
#include "io/hdf5_archive.hpp"

namespace vt {

namespace {

namespace fs = std::filesystem;

// Rewriting the whole XDMF after every frame is quadratic in the number of
// frames; a crash loses at most this much of the index (never the data, and
// a resume rebuilds the index from the HDF5 file).
constexpr double kXdmfRewriteSeconds = 2.0;

// Row-major n x columns (or n values when columns is 1).
template <class T>
void write_table(const h5::Group& group, const std::string& name, const std::vector<T>& values,
                 hsize_t columns) {
  const hsize_t rows = values.size() / columns;
  group.write(name, std::span<const T>(values),
              columns == 1 ? std::vector<hsize_t>{rows} : std::vector<hsize_t>{rows, columns});
}

// Rows of a dataset, or -1 when it does not exist.
std::int64_t rows_of(const h5::Group& group, const std::string& name) {
  if (!group.has(name)) return -1;
  return static_cast<std::int64_t>(group.dims(name).at(0));
}

std::string frame_group(std::int64_t step) { return fmt::format("/frames/step-{:012d}", step); }

// The Polyvertex connectivity 0 .. N-1, once per file: ParaView's XDMF reader
// makes cells only from explicit connectivity, and a grid of points without
// cells shows nothing (except through Glyph).
constexpr const char* kVertices = "/particle_vertices";

void write_vertices(const h5::Group& file, std::size_t n) {
  if (rows_of(file, kVertices) == static_cast<std::int64_t>(n)) return;
  if (file.has(kVertices)) file.remove(kVertices);
  std::vector<std::int32_t> vertices(n);
  for (std::size_t i = 0; i < n; ++i) vertices[i] = static_cast<std::int32_t>(i);
  write_table(file, kVertices, vertices, 1);
}

// The particle and wall data of one frame, in storage order.
void write_particles(const h5::Group& frame, const Simulation& sim) {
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
  const auto group = frame.create_group("particles");
  write_table(group, "position", position, 3);
  write_table(group, "radius", radius, 1);
  write_table(group, "velocity", velocity, 3);
  write_table(group, "spin", spin, 3);
  write_table(group, "force", force, 3);
  write_table(group, "coordination_number", coordination, 1);
  write_table(group, "id", id, 1);
}

// The cell's 8 corners (corner c has bit k set when it is on the high side
// of axis k) and each wall as the quad of the 4 corners on its side.
void write_walls(const h5::Group& frame, const Cell& cell) {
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
  const auto group = frame.create_group("walls");
  write_table(group, "corners", corners, 3);
  write_table(group, "quads", quads, 4);
  write_table(group, "normal_force", normal_force, 1);
  write_table(group, "stress", stress, 1);
}

// Touching sphere pairs as lines between the particles' positions. In a
// periodic cell a pair touching across a face is left out: the line between
// its two centres would cross the box.
std::int64_t write_contacts(const h5::Group& frame, const PairContacts& pc) {
  std::vector<std::int32_t> pairs;
  std::vector<double> normal, tangential;
  const auto across_a_face = [&](std::size_t c) {
    return pc.periodic && (pc.sx[c] != 0.0f || pc.sy[c] != 0.0f || pc.sz[c] != 0.0f);
  };
  for (std::size_t c = 0; c < pc.size(); ++c)
    if (pc.overlap[c] > 0.0 && !across_a_face(c)) {
      pairs.push_back(pc.a[c]);
      pairs.push_back(pc.b[c]);
      normal.push_back(pc.normal_force_magnitude(c));
      tangential.push_back(
          std::sqrt(pc.ftx[c] * pc.ftx[c] + pc.fty[c] * pc.fty[c] + pc.ftz[c] * pc.ftz[c]));
    }
  const auto group = frame.create_group("contacts");
  write_table(group, "pairs", pairs, 2);
  write_table(group, "normal_force", normal, 1);
  write_table(group, "tangential_force", tangential, 1);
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

// The opening of a frame's grid in the collection `block`. The block in the
// name tells the grids of one step apart in ParaView's list of grids.
std::string grid_open(const char* block, std::int64_t step, double time) {
  return fmt::format(
      "    <Grid Name=\"{} step {}\" GridType=\"Uniform\">\n      <Time Value=\"{}\"/>\n", block,
      step, time);
}

}  // namespace

std::string SnapshotFile::particles_grid(const std::string& h5, const Frame& f) {
  const std::string n = std::to_string(f.particles);
  const std::string at = f.group + "/particles/";
  std::string grid = grid_open("particles", f.step, f.time);
  grid += fmt::format(
      "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" "
      "NodesPerElement=\"1\">\n        {}\n      </Topology>\n"
      "      <Geometry GeometryType=\"XYZ\">\n        {}\n      </Geometry>\n",
      n, data_item(h5, kVertices, n, true), data_item(h5, at + "position", n + " 3", false));
  grid += attribute("radius", "Scalar", "Node", data_item(h5, at + "radius", n, false));
  for (const char* vector : {"velocity", "spin", "force"})
    grid += attribute(vector, "Vector", "Node", data_item(h5, at + vector, n + " 3", false));
  for (const char* scalar : {"coordination_number", "id"})
    grid += attribute(scalar, "Scalar", "Node", data_item(h5, at + scalar, n, true));
  return grid + "    </Grid>\n";
}

std::string SnapshotFile::walls_grid(const std::string& h5, const Frame& f) {
  const std::string at = f.group + "/walls/";
  std::string grid = grid_open("walls", f.step, f.time);
  grid += fmt::format(
      "      <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"6\">\n        {}\n"
      "      </Topology>\n      <Geometry GeometryType=\"XYZ\">\n        {}\n"
      "      </Geometry>\n",
      data_item(h5, at + "quads", "6 4", true), data_item(h5, at + "corners", "8 3", false));
  for (const char* scalar : {"normal_force", "stress"})
    grid += attribute(scalar, "Scalar", "Cell", data_item(h5, at + scalar, "6", false));
  return grid + "    </Grid>\n";
}

// An empty topology is not valid XDMF: a frame without touching pairs (the
// initial cloud) has no contacts grid.
std::string SnapshotFile::contacts_grid(const std::string& h5, const Frame& f) {
  if (f.contacts <= 0) return "";
  const std::string m = std::to_string(f.contacts), n = std::to_string(f.particles);
  const std::string at = f.group + "/contacts/";
  std::string grid = grid_open("contacts", f.step, f.time);
  grid += fmt::format(
      "      <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" "
      "NumberOfElements=\"{}\">\n        {}\n      </Topology>\n"
      "      <Geometry GeometryType=\"XYZ\">\n        {}\n      </Geometry>\n",
      m, data_item(h5, at + "pairs", m + " 2", true),
      data_item(h5, f.group + "/particles/position", n + " 3", false));
  for (const char* scalar : {"normal_force", "tangential_force"})
    grid += attribute(scalar, "Scalar", "Cell", data_item(h5, at + scalar, m, false));
  return grid + "    </Grid>\n";
}

SnapshotFile::SnapshotFile(const std::string& h5_path, bool contacts)
    : h5_path_(h5_path),
      xdmf_path_(fs::path(h5_path).replace_extension(".xdmf").string()),
      contacts_(contacts),
      file_(std::make_unique<h5::File>(h5::File::create(h5_path_))) {
  file_->create_group("frames");
  write_xdmf();
}

SnapshotFile::SnapshotFile(Reopen, const std::string& h5_path, bool contacts, std::int64_t step)
    : h5_path_(h5_path),
      xdmf_path_(fs::path(h5_path).replace_extension(".xdmf").string()),
      contacts_(contacts),
      file_(std::make_unique<h5::File>(
          h5::File::open(h5_path_, true, {}, "cannot reopen the snapshots to continue them"))) {
  const auto frames = file_->open_group("frames");
  for (const std::string& name : frames.members()) {  // in step order: the names are zero-padded
    const auto group = frames.open_group(name);
    Frame frame;
    frame.group = "/frames/" + name;
    frame.step = group.int_attribute("step");
    if (frame.step > step) {
      frames.remove(name);
      continue;
    }
    frame.time = group.double_attribute("time");
    frame.particles = rows_of(group, "particles/radius");
    frame.contacts = rows_of(group, "contacts/normal_force");
    frames_.push_back(frame);
  }
  file_->flush();
  write_xdmf();
}

SnapshotFile::~SnapshotFile() {
  file_.reset();
  const bool already_reported = xdmf_failed_;
  try {
    write_xdmf();
  } catch (const std::exception& error) {
    if (!already_reported) std::fprintf(stderr, "vibrotriax: %s\n", error.what());
  }
}

void SnapshotFile::write(const Simulation& sim) {
  if (!frames_.empty() && frames_.back().step == sim.step) return;
  Frame frame;
  frame.group = frame_group(sim.step);
  frame.step = sim.step;
  frame.time = static_cast<double>(sim.step) * sim.dt;  // as the series' t
  frame.particles = static_cast<std::int64_t>(sim.particles.size());
  {
    const auto group = file_->create_group(frame.group);
    group.set_attribute("step", frame.step);
    group.set_attribute("time", frame.time);
    write_vertices(*file_, sim.particles.size());
    write_particles(group, sim);
    write_walls(group, sim.cell);
    if (contacts_) frame.contacts = write_contacts(group, sim.pairs);
  }
  file_->flush();
  frames_.push_back(frame);
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_xdmf_).count() > kXdmfRewriteSeconds) write_xdmf();
}

void SnapshotFile::write_xdmf() {
  const std::string h5 = fs::path(h5_path_).filename().string();
  std::string particles, walls, contacts;
  for (const Frame& f : frames_) {
    particles += particles_grid(h5, f);
    walls += walls_grid(h5, f);
    contacts += contacts_grid(h5, f);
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
