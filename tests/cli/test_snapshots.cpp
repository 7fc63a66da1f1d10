// ParaView snapshots (output.snapshot_*): the XDMF sidecar is valid XML
// whose every DataItem names an HDF5 dataset of the stated shape and type
// (checked with Python's xml.etree and h5py, not our writer), the frames are
// those asked for, the per-particle data agree with the series, and a resume
// drops the frames written after its checkpoint.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace {

using namespace vt_cli_test;
using vt_test::python_has;
using vt_test::run_python;

// Every Uniform grid, DataItem and reference checked against the HDF5 file;
// prints one summary line, "OK particles=P walls=W contacts=C".
const char* kCheckXdmf = R"PY(
import os, sys
import xml.etree.ElementTree as ET
import h5py, numpy as np
xdmf, run_dir = sys.argv[1], sys.argv[2]
periodic = len(sys.argv) > 3 and sys.argv[3] == "periodic"
root = ET.parse(xdmf).getroot()
assert root.tag == "Xdmf", root.tag
domain = root.find("Domain")
counts = {}
with h5py.File(os.path.join(os.path.dirname(xdmf), "snapshots.h5"), "r") as h5:
    for collection in domain.findall("Grid"):
        assert collection.get("GridType") == "Collection", collection.attrib
        assert collection.get("CollectionType") == "Temporal", collection.attrib
        name = collection.get("Name")
        times = []
        for grid in collection.findall("Grid"):
            assert grid.get("GridType") == "Uniform", grid.attrib
            times.append(float(grid.find("Time").get("Value")))
            topology = grid.find("Topology")
            n_elements = int(topology.get("NumberOfElements"))
            for item in grid.iter("DataItem"):
                assert item.get("Format") == "HDF"
                file_name, path = item.text.strip().split(":", 1)
                assert file_name == "snapshots.h5", file_name
                assert path in h5, "missing dataset " + path
                data = h5[path]
                dims = tuple(int(d) for d in item.get("Dimensions").split())
                assert data.shape == dims, (path, data.shape, dims)
                kind = {"Float": "f", "Int": "i"}[item.get("NumberType")]
                assert data.dtype.kind == kind, (path, data.dtype)
                assert data.dtype.itemsize == int(item.get("Precision")), (path, data.dtype)
            for attribute in grid.findall("Attribute"):
                dims = attribute.find("DataItem").get("Dimensions").split()
                expected = {"Scalar": 1, "Vector": 2}[attribute.get("AttributeType")]
                assert len(dims) == expected, (attribute.get("Name"), dims)
                center = attribute.get("Center")
                assert center in ("Node", "Cell"), center
                if center == "Cell":
                    assert int(dims[0]) == n_elements, (attribute.get("Name"), dims)
            if name == "particles":
                assert topology.get("TopologyType") == "Polyvertex"
                position = grid.find("Geometry/DataItem").text.split(":", 1)[1]
                assert n_elements == h5[position].shape[0]
            if name == "walls":
                assert topology.get("TopologyType") == "Quadrilateral" and n_elements == 6
            if name == "contacts":
                assert topology.get("TopologyType") == "Polyline"
                pairs = h5[topology.find("DataItem").text.split(":", 1)[1]][:]
                n = h5[grid.find("Geometry/DataItem").text.split(":", 1)[1]].shape[0]
                assert pairs.min() >= 0 and pairs.max() < n and (pairs[:, 0] != pairs[:, 1]).all()
        assert times == sorted(times) and len(set(times)) == len(times), name
        counts[name] = len(times)

    # The last frame against the series' last sample (the same step).
    with h5py.File(os.path.join(run_dir, "results.h5"), "r") as results:
        s = results["series"]
        step = int(s["step"][-1])
        frame = h5["frames/step-%012d" % step]
        coordination = frame["particles/coordination_number"][:]
        n = coordination.size
        assert coordination.sum() / n == s["coordination_number"][-1], "coordination number"
        lines = frame["contacts/pairs"][:]
        if periodic:
            # The pairs that touch across a face are not drawn: fewer lines
            # than contacts, and every line shorter than half the box.
            assert 0 < lines.shape[0] * 2 < coordination.sum(), "contact count"
            position = frame["particles/position"][:]
            corners = frame["walls/corners"][:]
            box = corners.max(axis=0) - corners.min(axis=0)
            span = np.abs(position[lines[:, 0]] - position[lines[:, 1]])
            assert (span < 0.5 * box).all(), "a line across the box"
        else:
            assert lines.shape[0] * 2 == coordination.sum(), "contact count"
        corners = frame["walls/corners"][:]
        for k, axis in enumerate("xyz"):
            assert corners[:, k].min() == s["wall_%s_low" % axis][-1], axis
            assert corners[:, k].max() == s["wall_%s_high" % axis][-1], axis
        radius = frame["particles/radius"][:]
        position = frame["particles/position"][:]
        assert (position[:, 0] - radius >= corners[:, 0].min() - radius.max()).all()
        assert np.array_equal(np.sort(frame["particles/id"][:]), np.arange(n)), "ids"
print("OK particles=%d walls=%d contacts=%d" % (counts.get("particles", 0),
      counts.get("walls", 0), counts.get("contacts", 0)))
)PY";

TEST(SnapshotXdmf, IndexNamesDatasetsOfTheRightShapesAtTheRequestedSteps) {
  ASSERT_TRUE(python_has("h5py, numpy")) << "no h5py for /usr/bin/python3 (scripts/install-deps.sh)";
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(
      dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--set",
            "output.snapshot_every=4000", "--set", "output.snapshot_stage_ends=true", "--set",
            "output.snapshot_contacts=true"});
  ASSERT_EQ(r.code, 0) << r;
  ASSERT_TRUE(fs::exists(out + "/snapshots.xdmf"));

  // The frames: every 4000th step, the start and each stage end.
  const Json summary = read_json(out + "/summary.json");
  const auto compaction = static_cast<long>(summary.at("stages").at("compaction").at("steps").number());
  const auto shear = static_cast<long>(summary.at("stages").at("shear").at("steps").number());
  const auto total = static_cast<long>(summary.at("total_steps").number());
  std::set<long> steps = {0, compaction, compaction + shear, total};
  for (long s = 0; s <= total; s += 4000) steps.insert(s);

  const std::string checked = run_python(dir.path(), kCheckXdmf, {out + "/snapshots.xdmf", out});
  // The random cloud at step 0 touches nothing: no contacts grid there.
  EXPECT_EQ(checked, "OK particles=" + std::to_string(steps.size()) +
                         " walls=" + std::to_string(steps.size()) +
                         " contacts=" + std::to_string(steps.size() - 1) + "\n");
}

// A periodic cell's snapshots: the box drawn as the walls are, the series'
// faces at its corners, and no contact line across the box.
TEST(SnapshotXdmf, APeriodicCellDrawsItsBoxAndNoLineAcrossIt) {
  ASSERT_TRUE(python_has("h5py, numpy")) << "no h5py for /usr/bin/python3 (scripts/install-deps.sh)";
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(
      dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--set",
            "cell.boundary=\"periodic\"", "--set", "output.snapshot_stage_ends=true", "--set",
            "output.snapshot_contacts=true"});
  ASSERT_EQ(r.code, 0) << r;
  const std::string checked =
      run_python(dir.path(), kCheckXdmf, {out + "/snapshots.xdmf", out, "periodic"});
  EXPECT_EQ(checked, "OK particles=4 walls=4 contacts=3\n");
}

TEST(SnapshotXdmf, OffByDefault) {
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1",
                                    "--set", "vibration.duration=0.016"});
  ASSERT_EQ(r.code, 0) << r;
  EXPECT_FALSE(fs::exists(out + "/snapshots.h5"));
  EXPECT_FALSE(fs::exists(out + "/snapshots.xdmf"));
}

// What ParaView itself makes of the files: tests/external/paraview/paraview_test.sh
// (pvbatch and tests/external/paraview/paraview_check.py; ctest label paraview).

// The particle positions of one frame, bit for bit.
std::vector<double> frame_positions(const std::string& path, long step) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return {};
  char name[96];
  std::snprintf(name, sizeof name, "/frames/step-%012ld/particles/position", step);
  std::vector<double> values;
  const hid_t dataset = H5Dopen2(file, name, H5P_DEFAULT);
  if (dataset >= 0) {
    const hid_t space = H5Dget_space(dataset);
    values.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Sclose(space);
    H5Dclose(dataset);
  }
  H5Fclose(file);
  return values;
}

TEST(SnapshotResume, FramesAfterTheCheckpointAreDroppedAndWrittenAgain) {
  const ScratchDir dir;
  const std::string out = dir.file("out");
  const CliResult r = run_cli(
      dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--set",
            "output.snapshot_every=1000", "--set", "output.snapshot_stage_ends=true",
            "--checkpoint-every", "5000steps", "--keep", "3"});
  ASSERT_EQ(r.code, 0) << r;
  const std::string xdmf = read_file(out + "/snapshots.xdmf");
  const long total = static_cast<long>(read_json(out + "/summary.json").at("total_steps").number());
  const std::vector<double> final_positions = frame_positions(out + "/snapshots.h5", total);
  ASSERT_FALSE(final_positions.empty());

  // The oldest periodic checkpoint: every frame after it is written again.
  std::vector<std::string> periodic;
  for (const auto& entry : fs::directory_iterator(out + "/checkpoints"))
    if (entry.path().filename().string().rfind("step-", 0) == 0)
      periodic.push_back(entry.path().string());
  ASSERT_FALSE(periodic.empty());
  std::sort(periodic.begin(), periodic.end());
  const CliResult resumed =
      run_cli(dir, {"resume", out, "--from", periodic.front(), "--quiet", "--threads", "1"});
  ASSERT_EQ(resumed.code, 0) << resumed;
  EXPECT_EQ(read_file(out + "/snapshots.xdmf"), xdmf) << "the same frames at the same times";
  EXPECT_EQ(frame_positions(out + "/snapshots.h5", total), final_positions);
}

}  // namespace
