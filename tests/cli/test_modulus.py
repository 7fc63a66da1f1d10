#!/usr/bin/env python3
"""scripts/modulus.py on synthetic strain-controlled cycles of known curves.

    /usr/bin/python3 tests/cli/test_modulus.py [-v]

Cases whose secant modulus follows Darendeli's E_max / (1 + (eps / eps_r)^a)
exactly, with a different E_max per seed: the normalisation by each seed's
smallest amplitude must give the curve itself, the fit must return eps_r
and a, and the damping ratio must be half the loss factor. A sweep over
less than two decades, or of another key, is not a modulus curve.
"""

import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import modulus  # noqa: E402
from plot_common import Output  # noqa: E402

EPS_R, A = 2.5e-4, 0.9


class FakeSweep:
    def __init__(self, cases, keys):
        self.cases = {k: np.asarray(v) for k, v in cases.items()}
        self.keys = keys


def cycles(strains, keys=("vibration.amplitude",)):
    rows = {k: [] for k in ("case", "seed", "strain_amplitude", "dynamic_modulus", "loss_factor",
                            "mechanical_coordination_number_B", "sliding_fraction_B")}
    for seed, e_max in ((1, 3.0e7), (2, 3.3e7), (3, 2.8e7)):
        for eps in strains:
            rows["case"].append(len(rows["case"]))
            rows["seed"].append(seed)
            rows["strain_amplitude"].append(eps)
            # The smallest amplitude is the small-strain value exactly.
            rows["dynamic_modulus"].append(e_max * (1.0 + (strains[0] / EPS_R) ** A) /
                                           (1.0 + (eps / EPS_R) ** A))
            rows["loss_factor"].append(0.02 + 0.3 * eps / (eps + EPS_R))
            rows["mechanical_coordination_number_B"].append(4.6 - 0.1 * np.log10(eps / strains[0]))
            rows["sliding_fraction_B"].append(0.1)
    return FakeSweep(rows, list(keys))


class Modulus(unittest.TestCase):
    def test_the_fit_returns_the_curve_its_cases_follow(self):
        strains = list(np.logspace(-6, -3, 12))
        with tempfile.TemporaryDirectory() as tmp:
            rows, fit, small_strain = modulus.analyse("m", cycles(strains), Output(tmp))
            self.assertTrue(os.path.getsize(os.path.join(tmp, "m_modulus_damping.png")) > 20000)
        # E / E_max is the curve scaled so that its smallest amplitude is 1.
        scale = 1.0 + (strains[0] / EPS_R) ** A
        for (eps, ratio, damping, _, _, n), expected in zip(rows, strains):
            self.assertAlmostEqual(eps, expected, delta=1e-12 * expected)
            self.assertAlmostEqual(ratio, scale / (1.0 + (eps / EPS_R) ** A), places=12)
            self.assertAlmostEqual(damping, 0.5 * (0.02 + 0.3 * eps / (eps + EPS_R)), places=12)
            self.assertEqual(n, 3)
        # The smallest amplitude is 0.6 % below E_max; the fit of the scaled
        # curve comes out within that of the true one.
        self.assertAlmostEqual(fit[0] / EPS_R, 1.0, delta=0.03)
        self.assertAlmostEqual(fit[1], A, delta=0.03)
        self.assertLess(fit[2], 0.005)
        self.assertAlmostEqual(small_strain, np.mean([3.0e7, 3.3e7, 2.8e7]), delta=1.0)

    def test_only_a_sweep_of_the_amplitude_over_two_decades_is_a_curve(self):
        with tempfile.TemporaryDirectory() as tmp:
            self.assertIsNone(modulus.analyse("m", cycles(list(np.logspace(-5, -3.5, 6))), Output(tmp)))
            self.assertIsNone(modulus.analyse("m", cycles(list(np.logspace(-6, -3, 6)),
                                                          keys=("vibration.frequency",)), Output(tmp)))


if __name__ == "__main__":
    unittest.main()
