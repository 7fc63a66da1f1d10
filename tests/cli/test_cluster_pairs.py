#!/usr/bin/env python3
"""perf/cluster_pairs.py against cases counted by hand.

    /usr/bin/python3 tests/cli/test_cluster_pairs.py [-v]

Its lane counts back README's judgement of GROMACS's cluster-pair layout
(issue 16), so they are checked here: a row of spheres whose clusters and
cluster pairs are known, the orientation rule for 4x8 pairs, GROMACS-style
column clusters on a simple-cubic lattice (compact: one column, a run
along z), the script run on a checkpoint-shaped HDF5 file, and its error
for a file that is none.
"""

import importlib.util
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "perf", "cluster_pairs.py")
spec = importlib.util.spec_from_file_location("cluster_pairs", SCRIPT)
cluster_pairs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cluster_pairs)


class Lanes(unittest.TestCase):
    def test_a_row_of_eight_touching_neighbours(self):
        # Slots (i, i+1): clusters {0..3}, {4..7}; cluster pairs (0,0), (0,1),
        # (1,1): 3 x 16 lanes for 7 slots.
        a = np.arange(7)
        b = a + 1
        clusters = np.arange(8) // 4
        self.assertEqual(cluster_pairs.lanes(clusters, clusters, a, b, 4, 4), 48)

    def test_a_pair_listed_once_whichever_end_is_first(self):
        clusters = np.array([0, 0, 1, 1])
        a, b = np.array([0, 2]), np.array([3, 1])  # both between clusters 0 and 1
        self.assertEqual(cluster_pairs.lanes(clusters, clusters, a, b, 4, 4), 16)

    def test_four_by_eight_takes_the_orientation_with_fewer_pairs(self):
        # Particles 0..7: i-clusters of 4 {0..3}, {4..7}, one j-cluster of 8.
        # Listed from a, slots (0, 4) and (4, 5) are two (i, j) pairs; from
        # b, (1, 0) and (1, 0): one. So one 4x8 pair, 32 lanes.
        ci, cj = np.arange(8) // 4, np.zeros(8, dtype=int)
        a, b = np.array([0, 4]), np.array([4, 5])
        self.assertEqual(cluster_pairs.lanes(ci, cj, a, b, 4, 8), 32)


class ColumnClusters(unittest.TestCase):
    def test_lattice_clusters_are_compact_runs_along_z(self):
        # Simple-cubic, spacing d, stored in random order: clusters of 4 are
        # about cubic, of side 4^(1/3) d, so each one's members lie in one
        # column of that width and within 4 lattice planes along z.
        n, d = 8, 0.02
        grid = np.stack(np.meshgrid(*[np.arange(n) * d] * 3, indexing="ij"), -1).reshape(-1, 3)
        grid = grid[np.random.default_rng(7).permutation(len(grid))]  # storage order must not matter
        x, y, z = grid.T
        cluster = cluster_pairs.column_clusters(x, y, z, np.full(len(x), d / 2), 4)
        side = 4 ** (1 / 3) * d
        self.assertEqual(len(np.unique(cluster)), n**3 // 4)
        for c in np.unique(cluster):
            members = np.flatnonzero(cluster == c)
            self.assertEqual(len(members), 4)
            self.assertLess(np.ptp(x[members]), side)
            self.assertLess(np.ptp(y[members]), side)
            self.assertLessEqual(np.ptp(z[members]), 3 * d + 1e-12)


class Script(unittest.TestCase):
    def test_reports_the_lanes_of_a_checkpoint(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "state.h5")
            with h5py.File(path, "w") as f:
                x = np.arange(8) * 0.02
                f["particles/x"], f["particles/y"], f["particles/z"] = x, 0 * x, 0 * x
                f["particles/radius"] = np.full(8, 0.01)
                f["pairs/a"] = np.arange(7, dtype=np.int32)
                f["pairs/b"] = np.arange(1, 8, dtype=np.int32)
                f["pairs/overlap"] = np.array([1e-5, 1e-5, -1e-5, 1e-5, 1e-5, 1e-5, 1e-5])
            out = subprocess.run([sys.executable, SCRIPT, path], capture_output=True, text=True,
                                 check=True).stdout
        self.assertIn("8 particles, 7 candidate slots, 6 touching", out)
        self.assertRegex(out, r"storage\s+4x4:\s+48 lanes,\s+6\.9 per slot,\s+8\.0 per contact")

    def test_names_a_file_that_is_no_checkpoint(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "empty.h5")
            h5py.File(path, "w").close()
            run = subprocess.run([sys.executable, SCRIPT, path], capture_output=True, text=True)
        self.assertNotEqual(run.returncode, 0)
        self.assertIn(f"{path}: not a vibrotriax checkpoint", run.stderr)
        self.assertNotIn("Traceback", run.stderr)


if __name__ == "__main__":
    unittest.main()
