# What ParaView itself makes of a snapshot series, checked against the HDF5
# file read independently with h5py (the serial HDF5 library, not the one
# ParaView's readers use).
#
#   pvbatch tests/external/paraview/paraview_check.py DIR/snapshots.xdmf [DIR/snapshots.h5]
#
# Opens the .xdmf with the legacy "XDMF Reader" (the one README.md
# recommends) and, for every time step:
#  - the time axis is that of the HDF5 frames (same count, same values);
#  - the output is a multiblock with the blocks particles, walls and (when
#    the series has contacts at all) contacts, in that order and by name;
#  - particles: as many points as the frame has particles, one one-point
#    cell per particle, positions and every point array (radius, velocity,
#    spin, force, coordination_number, id) bit for bit equal to the frame;
#  - walls: the 8 corners bit for bit, the 6 quads' corner indices, and the
#    walls' normal_force and stress;
#  - contacts: empty when the frame has no touching pair, otherwise the
#    particle positions, one 2-point cell per pair with the pair's indices,
#    and the pairs' normal and tangential forces;
#  - the README's Glyph recipe (Extract Block /Root/particles, Sphere glyph,
#    Scale Array radius, Scale Factor 2, All Points) draws every particle
#    once, centred on its position, at its own radius.
# Prints one line, "OK frames=F blocks=particles,walls,contacts points=N ...",
# and exits 0; on any mismatch prints "FAIL: ..." lines and exits 1.
import os
import sys


def fail(messages):
    for message in messages:
        sys.stderr.write("FAIL: %s\n" % message)
    sys.stdout.write("FAIL: %d mismatch(es), first: %s\n" % (len(messages), messages[0]))
    sys.stdout.flush()
    sys.exit(1)


if len(sys.argv) not in (2, 3):
    fail(["usage: pvbatch paraview_check.py DIR/snapshots.xdmf [DIR/snapshots.h5]"])
xdmf_path = os.path.abspath(sys.argv[1])
h5_path = os.path.abspath(sys.argv[2]) if len(sys.argv) == 3 else os.path.join(
    os.path.dirname(xdmf_path), "snapshots.h5")
for path in (xdmf_path, h5_path):
    if not os.path.isfile(path):
        fail(["no such file: %s" % path])

try:
    import numpy as np
    import h5py
except ImportError as error:
    fail(["pvbatch's Python cannot import numpy/h5py (%s): install python3-h5py" % error])

from paraview import servermanager
from paraview.simple import XDMFReader, ExtractBlock, Glyph
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet, vtkDataObject
from vtkmodules.vtkFiltersSources import vtkSphereSource

# Sphere glyph resolution: with theta a multiple of 4 and phi odd, the
# sphere has points on both poles and on the equator at 0, 90, 180 and 270
# degrees, so its bounding box is exactly the sphere's (a 64 x 64 sphere falls
# 0.03 % short of it on x and y).
THETA, PHI = 16, 17
errors = []


def check(condition, message):
    if not condition:
        errors.append(message)
    return condition


def same(label, got, expected):
    """Bit-for-bit equality of two arrays (shape, then values)."""
    got, expected = np.asarray(got), np.asarray(expected)
    if not check(got.shape == expected.shape,
                 "%s: shape %s, HDF5 has %s" % (label, got.shape, expected.shape)):
        return False
    if got.size and not np.array_equal(got, expected):
        bad = np.argwhere(got != expected)
        first = tuple(int(i) for i in bad[0])
        detail = "%d of %d values differ, first at %s: %r != %r" % (
            len(bad), got.size, first, got[first].item(), expected[first].item())
        if np.issubdtype(got.dtype, np.floating):
            detail += ", max |diff| %.3g" % np.max(np.abs(got.astype(float) - expected))
        return check(False, "%s: %s" % (label, detail))
    return True


def cells(grid, label, points_per_cell):
    """The point ids of every cell of an unstructured grid, as (cells, k)."""
    n = grid.GetNumberOfCells()
    if n == 0:
        return np.zeros((0, points_per_cell), dtype=np.int64)
    offsets = vtk_to_numpy(grid.GetCells().GetOffsetsArray())
    connectivity = vtk_to_numpy(grid.GetCells().GetConnectivityArray())
    if not check(np.all(np.diff(offsets) == points_per_cell),
                 "%s: not every cell has %d point(s)" % (label, points_per_cell)):
        return None
    return connectivity.reshape(n, points_per_cell)


def arrays(attributes):
    return {attributes.GetArrayName(k): vtk_to_numpy(attributes.GetArray(k))
            for k in range(attributes.GetNumberOfArrays())}


def same_arrays(label, got, group):
    """The VTK arrays of a block are exactly the given HDF5 datasets, bit for bit."""
    check(sorted(got) == sorted(group),
          "%s: arrays %s, HDF5 has %s" % (label, sorted(got), sorted(group)))
    for name in sorted(set(got) & set(group)):
        same("%s %s" % (label, name), got[name], group[name])


# ---- the HDF5 file, read with h5py --------------------------------------
with h5py.File(h5_path, "r") as h5:
    frames = []
    for name in h5["frames"]:
        group = h5["frames"][name]
        frame = {"name": name, "step": int(group.attrs["step"]),
                 "time": float(group.attrs["time"])}
        for part in ("particles", "walls", "contacts"):
            if part in group:
                frame[part] = {k: group[part][k][()] for k in group[part]}
        frames.append(frame)
frames.sort(key=lambda f: f["step"])
if not frames:
    fail(["%s holds no frame" % h5_path])
has_contacts = any(len(f.get("contacts", {}).get("pairs", ())) for f in frames)
expected_names = ["particles", "walls"] + (["contacts"] if has_contacts else [])

# ---- ParaView ------------------------------------------------------------
reader = XDMFReader(FileNames=[xdmf_path])
reader.UpdatePipelineInformation()
times = reader.TimestepValues
times = [float(t) for t in times] if hasattr(times, "__len__") else [float(times)]
if not same("time steps", times, [f["time"] for f in frames]):
    fail(errors)

block = ExtractBlock(Input=reader, Selectors=["/Root/particles"])
glyph = Glyph(Input=block, GlyphType="Sphere")
glyph.ScaleArray = ["POINTS", "radius"]
glyph.ScaleFactor = 2.0
glyph.GlyphMode = "All Points"
glyph.GlyphType.ThetaResolution = THETA
glyph.GlyphType.PhiResolution = PHI
# ParaView's sphere glyph: a vtkSphereSource of radius 0.5 at the origin.
template = vtkSphereSource()
template.SetRadius(0.5)
template.SetThetaResolution(THETA)
template.SetPhiResolution(PHI)
template.Update()
per_sphere = template.GetOutput().GetNumberOfPoints()
if template.GetOutput().GetBounds() != (-0.5, 0.5, -0.5, 0.5, -0.5, 0.5):
    fail(["the %d x %d sphere glyph has bounds %s, not +-0.5" %
          (THETA, PHI, template.GetOutput().GetBounds())])

seen_names = None
points, pair_counts = [], []
for frame, t in zip(frames, times):
    at = "step %d (t=%r)" % (frame["step"], t)
    reader.UpdatePipeline(t)
    data = servermanager.Fetch(reader)
    if not check(data is not None and data.IsA("vtkMultiBlockDataSet"),
                 "%s: the reader gives %s, not a multiblock" %
                 (at, None if data is None else data.GetClassName())):
        continue
    info = data.GetInformation()
    if check(info.Has(vtkDataObject.DATA_TIME_STEP()), "%s: no DATA_TIME_STEP" % at):
        check(info.Get(vtkDataObject.DATA_TIME_STEP()) == t,
              "%s: the reader gives time %r" % (at, info.Get(vtkDataObject.DATA_TIME_STEP())))
    names = [data.GetMetaData(i).Get(vtkCompositeDataSet.NAME()) if data.HasMetaData(i) else None
             for i in range(data.GetNumberOfBlocks())]
    if not check(names == expected_names, "%s: blocks %s, expected %s" % (at, names, expected_names)):
        continue
    seen_names = names
    blocks = dict(zip(names, (data.GetBlock(i) for i in range(len(names)))))
    p = frame["particles"]
    n = len(p["radius"])
    points.append(n)

    # particles
    grid = blocks["particles"]
    label = "%s particles" % at
    if check(grid is not None, "%s: missing" % label):
        check(grid.GetNumberOfPoints() == n,
              "%s: %d points, HDF5 has %d particles" % (label, grid.GetNumberOfPoints(), n))
        check(grid.GetNumberOfCells() == n,
              "%s: %d cells, expected one vertex cell per particle (%d)" %
              (label, grid.GetNumberOfCells(), n))
        if grid.GetNumberOfPoints() == n:
            same("%s position" % label, vtk_to_numpy(grid.GetPoints().GetData()), p["position"])
            ids = cells(grid, label, 1)
            if ids is not None:
                same("%s vertex cells" % label, ids[:, 0], np.arange(grid.GetNumberOfCells()))
        same_arrays(label, arrays(grid.GetPointData()),
                    {k: v for k, v in p.items() if k != "position"})
        check(grid.GetCellData().GetNumberOfArrays() == 0, "%s: unexpected cell arrays" % label)

    # walls
    w = frame["walls"]
    grid = blocks["walls"]
    label = "%s walls" % at
    if check(grid is not None, "%s: missing" % label):
        same("%s corners" % label, vtk_to_numpy(grid.GetPoints().GetData()), w["corners"])
        quads = cells(grid, label, 4)
        if quads is not None:
            same("%s quads" % label, quads, w["quads"])
        check(all(grid.GetCellType(c) == 9 for c in range(grid.GetNumberOfCells())),
              "%s: not every cell is a VTK_QUAD" % label)
        same_arrays(label, arrays(grid.GetCellData()),
                    {k: v for k, v in w.items() if k not in ("corners", "quads")})

    # contacts: none in the HDF5 frame -> empty (or absent) block
    if has_contacts:
        c = frame.get("contacts", {"pairs": np.zeros((0, 2), np.int32)})
        m = len(c["pairs"])
        pair_counts.append(m)
        grid = blocks["contacts"]
        label = "%s contacts" % at
        if m == 0:
            if grid is not None:
                check(grid.GetNumberOfCells() == 0,
                      "%s: %d cells where the frame has no touching pair" %
                      (label, grid.GetNumberOfCells()))
        elif check(grid is not None, "%s: missing, HDF5 has %d pairs" % (label, m)):
            same("%s points" % label, vtk_to_numpy(grid.GetPoints().GetData()), p["position"])
            lines = cells(grid, label, 2)
            if lines is not None:
                same("%s pairs" % label, lines, c["pairs"])
            same_arrays(label, arrays(grid.GetCellData()),
                        {k: v for k, v in c.items() if k != "pairs"})

    # the Glyph recipe: every particle drawn once, where it is, at its size
    glyph.UpdatePipeline(t)
    spheres = servermanager.Fetch(glyph)
    it = spheres.NewIterator()
    it.InitTraversal()
    label = "%s glyphs" % at
    if not check(not it.IsDoneWithTraversal(), "%s: Glyph gives no data set" % label):
        continue
    surface = it.GetCurrentDataObject()
    check(surface.GetNumberOfPoints() == n * per_sphere,
          "%s: %d points, expected %d spheres of %d" %
          (label, surface.GetNumberOfPoints(), n, per_sphere))
    if surface.GetNumberOfPoints() != n * per_sphere:
        continue
    xyz = vtk_to_numpy(surface.GetPoints().GetData()).astype(np.float64)
    if not check(surface.GetPointData().GetArray("id") is not None,
                 "%s: the glyphs carry no id array" % label) or not check(
                     np.unique(p["id"]).size == n, "%s: particle ids not unique" % label):
        continue
    glyph_ids = vtk_to_numpy(surface.GetPointData().GetArray("id"))
    order = np.argsort(glyph_ids, kind="stable")
    row = {int(v): i for i, v in enumerate(p["id"])}
    if not check(np.array_equal(glyph_ids[order], np.repeat(np.sort(p["id"]), per_sphere)),
                 "%s: not exactly one sphere per particle id" % label):
        continue
    sphere = xyz[order].reshape(n, per_sphere, 3)
    rows = np.array([row[int(v)] for v in np.sort(p["id"])])
    radius, centre = p["radius"][rows], p["position"][rows]
    # each sphere's box is its particle's, centre +- radius on every axis
    # (the glyph points are float32: allow their rounding, and 1e-4 r)
    lo, hi = centre - radius[:, None], centre + radius[:, None]
    tol = 1e-4 * radius[:, None] + 4 * np.finfo(np.float32).eps * np.abs(centre)
    worst = np.maximum(np.abs(sphere.min(axis=1) - lo), np.abs(sphere.max(axis=1) - hi)) - tol
    if not check(np.all(worst <= 0),
                 "%s: %d sphere(s) not centred on their particle at its radius, worst id %d" %
                 (label, int(np.sum(np.any(worst > 0, axis=1))),
                  int(np.sort(p["id"])[np.argmax(worst.max(axis=1))]))):
        continue
    # and the whole set spans min(x - r) .. max(x + r) on every axis
    bounds = np.array(surface.GetBounds()).reshape(3, 2)
    low, high = lo.min(axis=0), hi.max(axis=0)
    slack = 1e-4 * p["radius"].max() + 4 * np.finfo(np.float32).eps * np.abs(centre).max()
    check(np.all(np.abs(bounds[:, 0] - low) < slack) and np.all(np.abs(bounds[:, 1] - high) < slack),
          "%s: bounds %s, the particles span %s .. %s" %
          (label, bounds.tolist(), low.tolist(), high.tolist()))

if errors:
    fail(errors)
counts = sorted(set(points))
print("OK frames=%d blocks=%s points=%s contacts=%s glyphs=%d" % (
    len(times), ",".join(seen_names), ",".join(str(c) for c in counts),
    ",".join(str(c) for c in pair_counts) if has_contacts else "none", len(points)))
