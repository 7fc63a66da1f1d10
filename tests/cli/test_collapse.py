#!/usr/bin/env python3
"""scripts/collapse.py on synthetic sweeps whose controlling variable is known.

    /usr/bin/python3 tests/cli/test_collapse.py [-v]

Two sweeps move the vibration's velocity and displacement in different
proportions (one at fixed frequency, one at fixed velocity), with delta_phi
a smooth function of the velocity alone plus a per-seed offset. The
collapse ranking must put the velocity first with a scatter at the seeds'
own (the noise floor, checked against a hand computation), and the
displacement, which only the first sweep moves with the velocity, far
above it. A sweep of an older version, without the field's columns, gives
no section at all.
"""

import math
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import collapse  # noqa: E402
from plot_common import Output  # noqa: E402

SEED_OFFSET = {1: -0.3, 2: 0.0, 3: 0.3}


class FakeSweep:
    """What collapse.py reads of plot_sweep.Sweep: the cases table and the varied keys."""

    def __init__(self, cases, keys):
        self.cases = {k: np.asarray(v) for k, v in cases.items()}
        self.keys = keys


def weakening(velocity):
    return -4.0 * math.log10(velocity / 1e-3) - 0.5


def synthetic_sweep(frequencies, amplitudes):
    """Cases at (f, A_v) pairs, seeds 1-3: velocity ~ A_v, displacement ~ A_v / f."""
    rows = {k: [] for k in ("case", "seed", "vibration.amplitude", "vibration.frequency", "delta_phi_deg",
                            "velocity_scaled", "displacement_scaled", "strain_amplitude")}
    case = 0
    for seed in (1, 2, 3):
        for f, a in zip(frequencies, amplitudes):
            velocity = 0.0134 * a
            rows["case"].append(case)
            rows["seed"].append(seed)
            rows["vibration.amplitude"].append(a)
            rows["vibration.frequency"].append(f)
            rows["velocity_scaled"].append(velocity)
            rows["displacement_scaled"].append(0.5 * a / f)
            rows["strain_amplitude"].append(a / (2 * math.pi * f))
            rows["delta_phi_deg"].append(weakening(velocity) + SEED_OFFSET[seed])
            case += 1
    return FakeSweep(rows, ["vibration.amplitude", "vibration.frequency"])


class Collapse(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        amplitude = synthetic_sweep([125.0] * 6, [0.06, 0.1, 0.2, 0.5, 1.0, 1.5])
        frequency = synthetic_sweep([25.0, 50.0, 100.0, 200.0, 400.0, 800.0], [0.735] * 6)
        self.sweeps = [("amplitude", amplitude), ("frequency", frequency)]

    def tearDown(self):
        self.tmp.cleanup()

    def test_the_controlling_variable_collapses_the_cases_to_the_seed_scatter(self):
        out = Output(self.tmp.name)
        cases, ranked, floor = collapse.analyse(self.sweeps, out)
        # The seeds' offsets -0.3, 0, 0.3 at each of 12 points: a pooled
        # standard deviation (n - 1 per point) of 0.3.
        self.assertAlmostEqual(floor, 0.3, places=12)
        names = [r[0] for r in ranked]
        self.assertEqual(names[0], "velocity_scaled")
        by_name = {r[0]: r[3] for r in ranked}
        # The cubic in log v fits the straight line exactly: only the seeds'
        # offsets remain (their RMS with the fit's 4 degrees of freedom).
        expected = math.sqrt(12 * 2 * 0.09 / (len(cases["delta_phi_deg"]) - 4))
        self.assertAlmostEqual(by_name["velocity_scaled"], expected, places=9)
        self.assertGreater(by_name["displacement_scaled"], 3 * floor)
        self.assertGreater(by_name["strain_amplitude"], 3 * floor)
        # Variables the cases do not have are left out, not ranked as NaN.
        self.assertNotIn("granular_temperature_B", names)
        self.assertTrue(os.path.getsize(os.path.join(self.tmp.name, "collapse.png")) > 20000)

    def test_sweeps_without_the_field_columns_give_no_section(self):
        old = FakeSweep({"case": [0, 1], "seed": [1, 1], "delta_phi_deg": [-1.0, -2.0],
                         "vibration.amplitude": [0.1, 0.2]}, ["vibration.amplitude"])
        self.assertIsNone(collapse.analyse([("old", old)], Output(self.tmp.name)))


if __name__ == "__main__":
    unittest.main()
