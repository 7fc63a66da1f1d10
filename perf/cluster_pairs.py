#!/usr/bin/env python3
"""How much arithmetic a GROMACS-style cluster-pair kernel would spend per
contact on a DEM packing (issue 16).

GROMACS's nbnxm kernels group particles into spatial clusters of 4 and
compute every pair of an i-cluster of 4 with a j-cluster of 4 (or 8) in
SIMD, masking the pairs beyond the cutoff: whole clusters are loaded as
vectors, so no gathers, at the price of lanes that compute pairs which do
not interact. This script counts those lanes on a real packing: for every
candidate slot (a, b) of a checkpoint (the pairs the pair loop computes) it
finds the cluster pair holding it, and reports the lanes per candidate slot
and per touching contact, for two clusterings:

  storage  4 consecutive particles in the solver's storage order (cell
           order, x fastest: each cluster a short run along x);
  columns  GROMACS's own: columns in x-y of about 4 particles' cross-section,
           sorted by z and cut into runs of 4 (compact clusters).

A cluster-pair kernel pays only if its lanes per slot are fewer than what
the gathers it saves cost relative to the arithmetic.

  perf/cluster_pairs.py CHECKPOINT.h5 [...]
"""
import sys

import h5py
import numpy as np


def column_clusters(x, y, z, radius, size):
    """Cluster index of each particle, GROMACS style (nbnxm grid)."""
    n = len(x)
    # The box the spheres fill: their centres' extent plus a diameter (exact
    # for a simple-cubic lattice).
    diameter = 2.0 * np.mean(radius)
    extent_x, extent_y, extent_z = (np.ptp(c) + diameter for c in (x, y, z))
    # Clusters about cubic: columns of side (volume per particle * size)^(1/3),
    # each cut along z into runs of `size`.
    side = (extent_x * extent_y * extent_z / n * size) ** (1.0 / 3.0)
    # Whole columns across each extent; the last takes the remainder.
    def column_of(c, extent):
        columns = max(1, int(extent / side))
        return np.minimum(((c - c.min()) / side).astype(int), columns - 1)
    cx, cy = column_of(x, extent_x), column_of(y, extent_y)
    column = cx * (cy.max() + 1) + cy
    order = np.lexsort((z, column))
    cluster = np.empty(n, dtype=np.int64)
    # Each column's particles, by z, in runs of `size`; a column's last
    # cluster may be partial (GROMACS pads it with dummies).
    next_cluster = 0
    boundaries = np.flatnonzero(np.diff(column[order])) + 1
    for run in np.split(order, boundaries):
        cluster[run] = next_cluster + np.arange(len(run)) // size
        next_cluster += (len(run) + size - 1) // size
    return cluster


def lanes(ci, cj, a, b, i_size, j_size):
    """SIMD lanes a cluster-pair kernel computes for the slots (a, b): the
    distinct cluster pairs holding them times the lanes of each. With one
    clustering for both ends (cj is ci) a pair is unordered; otherwise the
    slots are listed all from their "a" ends or all from their "b" ends,
    whichever gives fewer cluster pairs (in the kernel's favour)."""
    def distinct(first, second):
        return len(np.unique(first * (second.max() + 1) + second))
    if cj is ci:
        count = distinct(np.minimum(ci[a], ci[b]), np.maximum(ci[a], ci[b]))
    else:
        count = min(distinct(ci[a], cj[b]), distinct(ci[b], cj[a]))
    return count * i_size * j_size


def report(path):
    with h5py.File(path, "r") as f:
        x, y, z = (f["particles/" + k][()] for k in "xyz")
        radius = f["particles/radius"][()]
        a, b = f["pairs/a"][()], f["pairs/b"][()]
        touching = int(np.count_nonzero(f["pairs/overlap"][()] > 0.0))
    n, slots = len(x), len(a)
    print(f"{path}: {n} particles, {slots} candidate slots, {touching} touching")
    storage = np.arange(n)
    for name, c4, c8 in (
        ("storage", storage // 4, storage // 8),
        ("columns", column_clusters(x, y, z, radius, 4), column_clusters(x, y, z, radius, 8)),
    ):
        for i_size, j_size, cj in ((4, 4, c4), (4, 8, c8)):
            computed = lanes(c4, cj, a, b, i_size, j_size)
            print(f"  {name:8s} {i_size}x{j_size}: {computed:9d} lanes, "
                  f"{computed / slots:5.1f} per slot, {computed / max(touching, 1):5.1f} per contact")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for path in sys.argv[1:]:
        try:
            report(path)
        except (OSError, KeyError) as error:
            sys.exit(f"cluster_pairs.py: {path}: not a vibrotriax checkpoint ({error})")
