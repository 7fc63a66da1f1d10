#!/usr/bin/env python3
"""scripts/plot.py and scripts/study_report.py on synthetic directories with
known values (real runs: tests/cli/test_plot.cpp).

    /usr/bin/python3 tests/cli/test_plot_synthetic.py [-v]

Builds, with h5py, run directories (with and without the micromechanics,
the energy ledger and the period table), sweep directories (one key, a 2-D
grid, a zip, a categorical key, an old vary = "amplitude" file without
varied_keys) and a study directory (one sweep complete, one with a case
missing), runs the scripts as a user would, and checks:
  - the exact set of figures each directory kind gives, each PNG > 20 kB
    with the PNG signature and each SVG > 20 kB holding <svg ... </svg>;
  - old files give exactly the old figures, with nothing on stderr;
  - what the figures say (in-process, by their text objects): axis labels
    from the unit attributes, categorical ticks, a log axis beyond a factor
    20, one line per value of the other key of a grid, the curve without
    vibration only for sweeps forked at point A, the closure error per stage;
  - report.md holds the mean ± std values computed here by hand, the n of a
    parameter point with a seed missing, the missing case by number, and
    every inline figure link resolves to a file.
Uses only the standard library, numpy, h5py and matplotlib. Exits non-zero on
any failure.
"""

import csv
import itertools
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
import urllib.parse

import numpy as np
import h5py

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPTS = os.path.join(ROOT, "scripts")
PLOT = os.path.join(SCRIPTS, "plot.py")
STUDY_REPORT = os.path.join(SCRIPTS, "study_report.py")

OLD_RUN_FIGURES = {"stress_strain", "dilatancy", "vibration_time"}
NEW_RUN_FIGURES = OLD_RUN_FIGURES | {"micromechanics_time", "energy_stages", "dynamic_response"}

# Seed offsets: with three seeds every parameter point's results spread by
# exactly these steps, so the sample standard deviation is the step.
OFFSETS = (-1.0, 0.0, 1.0)
PHI_A_STEP, DELTA_PHI_STEP, DELTA_EPS_V_STEP = 0.5, 1.5, 0.0002

# Energy ledger per stage (J) and its closure error, (W - sinks) / W.
LEDGERS = {
    "compaction": dict(work_boundary=2.0, energy_kinetic=0.001, energy_elastic=0.8, dissipated_viscous=0.5,
                       dissipated_friction=0.0, dissipated_damping=0.69),
    "shear": dict(work_boundary=0.05, energy_kinetic=0.0001, energy_elastic=-0.002, dissipated_viscous=0.01,
                  dissipated_friction=0.03, dissipated_damping=0.011),
    "vibration": dict(work_boundary=0.004, energy_kinetic=0.00001, energy_elastic=-0.0003,
                      dissipated_viscous=0.0015, dissipated_friction=0.0024, dissipated_damping=0.0004),
}
CLOSURE_TEXT = {"compaction": "closure error 0.45 %", "shear": "closure error 1.8 %",
                "vibration": "closure error -0.25 %"}

MICROMECHANICS = ("mechanical_coordination_number", "rattler_fraction", "sliding_fraction",
                  "sliding_fraction_strong", "fabric_anisotropy", "fabric_anisotropy_strong",
                  "fabric_anisotropy_weak", "force_fabric_anisotropy", "force_fabric_anisotropy_strong",
                  "force_fabric_anisotropy_weak", "fabric_zz", "fabric_zz_strong", "fabric_zz_weak")
LEDGER_SERIES = ("work_boundary", "energy_kinetic", "energy_elastic", "dissipated_viscous",
                 "dissipated_friction", "dissipated_damping")


def sigma_of(phi_deg, pressure):
    """sigma_z for a friction angle: the inverse of asin((s - P) / (s + P))."""
    s = math.sin(math.radians(phi_deg))
    return pressure * (1 + s) / (1 - s)


def config_text(amplitude, frequency, pressure, seed, enabled=True):
    return (f"[compaction]\npressure = {pressure}\n\n"
            f"[vibration]\nenabled = {'true' if enabled else 'false'}\n"
            f"amplitude = {amplitude}\nfrequency = {frequency}\nduration = 0.064\nwindow_periods = 2.0\n\n"
            f"[random]\nseed = {seed}\n")


def shear_stage(t0, n, pressure, sigma_a, eps_v_a, first, last):
    """The monotonic shear from fraction `first` to `last` of the way to point A."""
    frac = np.linspace(first, last, n)
    shape = (1 - np.exp(-5 * frac)) / (1 - np.exp(-5.0))
    return dict(t=t0 + 0.2 * frac, phase=np.full(n, 2), eps_z=-0.002 * frac,
                eps_v=eps_v_a * np.sin(0.5 * np.pi * np.minimum(frac, 1.0)),
                sigma_z=pressure + (sigma_a - pressure) * shape)


def vibration_stage(t_a, periods, m):
    """20 samples per period: sigma_z oscillates about a mean that drops from A
    to B. m: the model's amplitude, frequency, sigma_a, sigma_b, eps_v_a, delta_eps_v."""
    amplitude, frequency, sigma_a, sigma_b = m["amplitude"], m["frequency"], m["sigma_a"], m["sigma_b"]
    n = 20 * periods
    tau = (np.arange(n) + 1) / (20.0 * frequency)
    w = 2 * np.pi * frequency
    a_d = amplitude / w
    mean = sigma_b + (sigma_a - sigma_b) * np.exp(-tau * frequency / 1.5)
    swing = 0.2 * sigma_a * (0.6 + 0.4 * np.exp(-tau * frequency / 2))
    return dict(t=t_a + tau, phase=np.full(n, 3), eps_z=-0.002 - a_d * (1 - np.cos(w * tau)),
                eps_v=(m["eps_v_a"] + m["delta_eps_v"] * (1 - np.exp(-tau * frequency / 2))
                       + 0.1 * a_d * np.sin(w * tau)),
                sigma_z=mean + swing * np.sin(w * tau - 0.3))


def period_table(t_a, periods, m):
    """What the C++ computes per whole period, from the same model."""
    amplitude, frequency, sigma_a, sigma_b = m["amplitude"], m["frequency"], m["sigma_a"], m["sigma_b"]
    p = np.arange(periods)
    mid = (p + 0.5) / frequency
    swing = 0.2 * sigma_a * (0.6 + 0.4 * np.exp(-mid * frequency / 2))
    a_d = amplitude / (2 * np.pi * frequency)
    lag = np.full(periods, np.degrees(0.3))
    return dict(period=p, t_start=t_a + p / frequency,
                sigma_z_mean=sigma_b + (sigma_a - sigma_b) * np.exp(-mid * frequency / 1.5),
                sigma_z_amplitude=swing, eps_z_amplitude=np.full(periods, a_d), phase_lag_deg=lag,
                dynamic_modulus=swing / a_d, loss_factor=np.tan(np.radians(lag)),
                eps_v_mean=m["eps_v_a"] + m["delta_eps_v"] * (1 - np.exp(-mid * frequency / 2)),
                sliding_fraction_mean=0.05 + 0.02 * np.exp(-p / 2.0),
                fabric_anisotropy_mean=0.3 - 0.05 * np.exp(-p / 2.0))


def full_series(stages, pressure, new):
    """Every column of results.h5's series from the stages' t, phase, eps_z, eps_v, sigma_z."""
    s = {key: np.concatenate([st[key] for st in stages]) for key in stages[0]}
    n, t = len(s["t"]), s["t"]
    sz = s["sigma_z"]
    s.update(step=np.arange(n) * 16, q=sz - pressure, p=(sz + 2 * pressure) / 3,
             phi=np.degrees(np.arcsin((sz - pressure) / (sz + pressure))),
             sigma_x=np.full(n, pressure), sigma_y=np.full(n, pressure),
             eps_x=(s["eps_v"] - s["eps_z"]) / 2, eps_y=(s["eps_v"] - s["eps_z"]) / 2,
             coordination_number=4.5 + 0.2 * np.sin(300 * t), porosity=np.full(n, 0.4),
             kinetic_energy=1e-6 * (1 + np.sin(500 * t) ** 2), unbalanced_force=np.full(n, 0.005))
    for axis in "xyz":
        s[f"wall_{axis}_low"], s[f"wall_{axis}_high"] = np.full(n, -0.06), np.full(n, 0.06)
    if new:
        wave = np.sin(2 * np.pi * 125 * t)
        for k, name in enumerate(MICROMECHANICS):
            s[name] = 0.1 + 0.05 * k + 0.02 * wave
        s["mechanical_coordination_number"] = 4.8 + 0.3 * wave
        work = 2.0 * t / t[-1]
        for k, name in enumerate(LEDGER_SERIES):
            s[name] = work if k == 0 else work * 0.19
        s["energy_closure_error"] = np.full(n, 0.005)
    return s


def write_group(group, columns):
    for name, values in columns.items():
        values = np.asarray(values)
        if values.dtype.kind in "OU":
            dataset = group.create_dataset(name, data=values.astype(object), dtype=h5py.string_dtype())
        else:
            dataset = group.create_dataset(name, data=values)
        dataset.attrs["unit"] = UNITS.get(name, "1")
        dataset.attrs["description"] = f"synthetic {name}"


UNITS = {"t": "s", "t_start": "s", "sigma_z": "Pa", "sigma_x": "Pa", "sigma_y": "Pa", "q": "Pa", "p": "Pa",
         "phi": "deg", "sigma_z_mean": "Pa", "sigma_z_amplitude": "Pa", "dynamic_modulus": "Pa",
         "phase_lag_deg": "deg", "kinetic_energy": "J", "A_v": "1/s", "f_v": "Hz", "A_a": "1/s^2",
         "phi_A_deg": "deg", "phi_B_deg": "deg", "delta_phi_deg": "deg", "wall_seconds": "s",
         "vibration.amplitude": "1/s", "vibration.frequency": "Hz", "compaction.pressure": "Pa",
         "vibration.axis": ""}
UNITS.update({name: "J" for name in LEDGER_SERIES})


def write_run(path, phi_a=14.0, phi_b=10.0, eps_v_a=-0.0007, delta_eps_v=0.0007, pressure=40e3,
              amplitude=0.735, frequency=125.0, vibrated=True, new=True, start="start", seed=1, periods=8):
    """A run directory whose summary holds exactly these results; `start` is
    "start" (all three stages) or "point A" (a case forked there: A, then the vibration)."""
    os.makedirs(path)
    sigma_a, sigma_b = sigma_of(phi_a, pressure), sigma_of(phi_b, pressure)
    stages = []
    if start == "start":
        t = np.linspace(0.0, 0.09, 40)
        stages.append(dict(t=t, phase=np.full(40, 1), eps_z=0.3 * (1 - t / 0.09), eps_v=0.9 * (1 - t / 0.09),
                           sigma_z=pressure * (0.05 + 0.95 * t / 0.09)))
        stages.append(shear_stage(0.09, 100, pressure, sigma_a, eps_v_a, 0.01, 1.0))
    else:
        stages.append(shear_stage(0.09, 1, pressure, sigma_a, eps_v_a, 1.0, 1.0))
    t_a = 0.29
    model = dict(amplitude=amplitude, frequency=frequency, sigma_a=sigma_a, sigma_b=sigma_b, eps_v_a=eps_v_a,
                 delta_eps_v=delta_eps_v)
    if vibrated:
        stages.append(vibration_stage(t_a, periods, model))
    else:  # the shear continues past A
        stages.append(shear_stage(0.09, 60, pressure, sigma_a * 1.01, eps_v_a, 1.01, 1.3))
    with h5py.File(os.path.join(path, "results.h5"), "w") as f:
        f.attrs["config"] = config_text(amplitude, frequency, pressure, seed, vibrated)
        write_group(f.create_group("series"), full_series(stages, pressure, new))
        if new and vibrated:
            write_group(f.create_group("periods"), period_table(t_a, periods, model))
    last = "vibration" if vibrated else "shear past A"
    summary = dict(status="completed", vibration=vibrated, phi_A_deg=phi_a, phi_B_deg=phi_b,
                   delta_phi_deg=phi_b - phi_a, sigma_z_A=sigma_a, sigma_z_B=sigma_b, eps_z_A=-0.002,
                   eps_v_A=eps_v_a, eps_v_B=eps_v_a + delta_eps_v, delta_eps_v=delta_eps_v,
                   stages={name: dict(steps=1000, sim_seconds=0.1, wall_seconds=0.5)
                           for name in ("compaction", "shear", last)},
                   wall_seconds=1.5)
    if new:
        summary["energy"] = {"compaction": LEDGERS["compaction"], "shear": LEDGERS["shear"],
                             last: LEDGERS["vibration"]}
        summary["energy_closure_error_max"] = 0.02
    with open(os.path.join(path, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary


def design(point, seed_index):
    """The results of parameter point i for seed j: means set by the point, a
    spread of exactly one step by the seed."""
    off = OFFSETS[seed_index]
    return dict(phi_a=14.0 + PHI_A_STEP * off, delta_phi=-(1.0 + point) + DELTA_PHI_STEP * off,
                eps_v_a=-0.0007, delta_eps_v=0.0007 + 0.0001 * point + DELTA_EPS_V_STEP * off)


def write_sweep(path, keys, layout="grid", seeds=(1, 2, 3), fork_point="point A", vary=None, legacy=False,
                drop=()):
    """A sweep directory over keys [(name, values)]: every case's run, each
    seed's base, sweep-cases.csv and sweep.h5 (without the rows of `drop`,
    as a partial sweep has them). Returns the cases' columns as written."""
    names = [name for name, _ in keys]
    values = [v for _, v in keys]
    points = list(itertools.product(*values)) if layout == "grid" else list(zip(*values))
    n = len(points)
    os.makedirs(path)
    rows, listed = [], []
    start = "point A" if fork_point == "point A" else "start"
    for j, seed in enumerate(seeds):
        write_run(os.path.join(path, f"seed-{seed}", "base"), phi_a=design(0, j)["phi_a"],
                  phi_b=design(0, j)["phi_a"] + 0.5, vibrated=False, new=not legacy, seed=seed)
        for i, point in enumerate(points):
            k = j * n + i
            listed.append(dict(case=k, seed=seed))
            if k in drop:
                continue
            d = design(i, j)
            setting = dict(zip(names, point))
            a_v = float(setting.get("vibration.amplitude", setting.get("A_v", 0.735)))
            f_v = float(setting.get("vibration.frequency", 125.0))
            pressure = float(setting.get("compaction.pressure", 40e3))
            summary = write_run(os.path.join(path, f"case-{k}"), phi_a=d["phi_a"],
                                phi_b=d["phi_a"] + d["delta_phi"], eps_v_a=d["eps_v_a"],
                                delta_eps_v=d["delta_eps_v"], pressure=pressure, amplitude=a_v,
                                frequency=f_v, new=not legacy, start=start, seed=seed)
            row = dict(case=k, seed=seed)
            row.update({name: value for name, value in setting.items() if name != "A_v"})
            row.update(A_v=a_v, f_v=f_v, A_d=a_v / (2 * np.pi * f_v), A_a=a_v * 2 * np.pi * f_v,
                       phi_A_deg=summary["phi_A_deg"], phi_B_deg=summary["phi_B_deg"],
                       delta_phi_deg=summary["delta_phi_deg"], eps_v_A=summary["eps_v_A"],
                       eps_v_B=summary["eps_v_B"], delta_eps_v=summary["delta_eps_v"], wall_seconds=0.5)
            if not legacy:
                row.update(permanent_axial_strain=-1e-4 * (i + 1),
                           permanent_volumetric_strain=d["delta_eps_v"])
            rows.append(row)
    cases = {name: np.array([r[name] for r in rows]) for name in rows[0]}
    with h5py.File(os.path.join(path, "sweep.h5"), "w") as f:
        f.attrs["vary"] = vary or ("amplitude" if legacy else layout)
        if not legacy:
            f.attrs["varied_keys"] = "\n".join(names)
            f.attrs["layout"] = layout
            f.attrs["fork_point"] = fork_point
        write_group(f.create_group("cases"), cases)
        if len(seeds) > 1:
            write_group(f.create_group("stats"), stats_of(cases, names))
    with open(os.path.join(path, "sweep-cases.csv"), "w", newline="") as f:
        f.write(f"# synthetic sweep; vary = {vary or layout}\n")
        writer = csv.DictWriter(f, fieldnames=["case", "seed"])
        writer.writeheader()
        writer.writerows(listed)
    return cases


def stats_of(cases, names):
    """sweep.h5's stats: per parameter point, the seeds and the mean and sample std of each result."""
    points = list(dict.fromkeys(tuple(cases[k][i] for k in names) for i in range(len(cases["case"]))))
    masks = [np.logical_and.reduce([cases[k] == v for k, v in zip(names, p)]) for p in points]
    stats = {name: np.array([cases[name][m][0] for m in masks])
             for name in names + ["A_v", "f_v", "A_d", "A_a"]}
    stats["seeds"] = np.array([m.sum() for m in masks])
    for result in ("phi_A_deg", "phi_B_deg", "delta_phi_deg", "eps_v_A", "eps_v_B", "delta_eps_v",
                   "permanent_axial_strain", "permanent_volumetric_strain", "wall_seconds"):
        if result in cases:
            stats[f"{result}_mean"] = np.array([cases[result][m].mean() for m in masks])
            stats[f"{result}_std"] = np.array([cases[result][m].std(ddof=1) if m.sum() > 1 else np.nan
                                               for m in masks])
    return stats


def run_script(script, *args):
    result = subprocess.run([sys.executable, script, *args], capture_output=True, text=True)
    return result


def figure_names(directory):
    return {os.path.splitext(name)[0] for name in os.listdir(os.path.join(directory, "figures"))}


def captured_figures(call):
    """Run a plotting call in this process with save() replaced, and return each
    figure's texts and x scales by name: what a reader would see, checkable."""
    if SCRIPTS not in sys.path:
        sys.path.insert(0, SCRIPTS)
    import plot_common
    import plot_run
    import plot_sweep
    seen = {}

    def capture(fig, out, name):
        texts = [t.get_text() for t in fig.findobj(plot_common.matplotlib.text.Text) if t.get_text()]
        legend = [label for ax in fig.axes for label in ax.get_legend_handles_labels()[1]]
        xscales = [ax.get_xscale() for ax in fig.axes]
        seen[out.prefix + name] = dict(texts=texts, xscales=xscales, legend=legend)
        plot_common.plt.close(fig)
    saved = (plot_run.save, plot_sweep.save)
    plot_run.save = plot_sweep.save = capture
    try:
        call(plot_common, plot_run, plot_sweep)
    finally:
        plot_run.save, plot_sweep.save = saved
    return seen


class FigureChecks(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot-synthetic-")

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def path(self, *parts):
        return os.path.join(self.tmp, *parts)

    def assertFigure(self, figures_dir, name):
        """A PNG and an SVG with more than an empty canvas in them."""
        with open(os.path.join(figures_dir, name + ".png"), "rb") as f:
            png = f.read()
        with open(os.path.join(figures_dir, name + ".svg")) as f:
            svg = f.read()
        self.assertEqual(png[:8], b"\x89PNG\r\n\x1a\n", name)
        self.assertGreater(len(png), 20000, f"near-empty {name}.png")
        self.assertGreater(len(svg), 20000, f"near-empty {name}.svg")
        self.assertIn("<svg", svg, name)
        self.assertIn("</svg>", svg, name)

    def assertPlots(self, directory, expected, *args, quiet=False):
        """plot.py on a directory gives exactly these figures, each non-trivial."""
        result = run_script(PLOT, directory, *args)
        self.assertEqual(result.returncode, 0, result.stderr)
        if quiet:
            self.assertEqual(result.stderr, "")
        self.assertEqual(figure_names(directory), set(expected))
        for name in expected:
            self.assertFigure(os.path.join(directory, "figures"), name)
            self.assertIn(os.path.join(directory, "figures", name + ".svg"), result.stdout)


class RunFigures(FigureChecks):
    def test_a_new_run_gives_the_micromechanics_energy_and_dynamic_figures(self):
        write_run(self.path("vib"))
        write_run(self.path("novib"), phi_b=14.5, vibrated=False)
        self.assertPlots(self.path("vib"), NEW_RUN_FIGURES, "--novib", self.path("novib"), quiet=True)

    def test_an_old_run_gives_exactly_the_old_figures(self):
        write_run(self.path("vib"), new=False)
        write_run(self.path("novib"), vibrated=False, new=False)
        self.assertPlots(self.path("vib"), OLD_RUN_FIGURES, "--novib", self.path("novib"), quiet=True)
        self.assertPlots(self.path("novib"), {"stress_strain", "dilatancy"}, quiet=True)

    def test_the_figures_say_what_the_data_hold(self):
        write_run(self.path("vib"))
        seen = captured_figures(lambda common, run, sweep: run.run_figures(
            common.Run(self.path("vib")), None, common.Output(self.path("out"))))
        energy = seen["energy_stages"]["texts"]
        for stage, closure in CLOSURE_TEXT.items():
            self.assertIn(f"{stage}\n{closure}", energy)
        self.assertTrue(any("2 %" in t for t in energy), energy)  # energy_closure_error_max
        micro = seen["micromechanics_time"]["legend"]
        for label in ("all contacts", "strong network", "weak network", "rattler fraction",
                      "mechanical Z_m (rattlers excluded)"):
            self.assertIn(label, micro)
        self.assertIn("dynamic modulus (MPa)", seen["dynamic_response"]["texts"])

    def test_a_directory_without_results_is_an_error(self):
        os.makedirs(self.path("empty"))
        result = run_script(PLOT, self.path("empty"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("neither results.h5 nor sweep.h5", result.stderr)


class SweepFigures(FigureChecks):
    def sweep_texts(self, directory):
        return captured_figures(lambda common, run, sweep: sweep.sweep_figures(
            directory, common.Output(self.path("captured"))))

    def test_one_key_forked_after_compaction(self):
        write_sweep(self.path("s"), [("particles.friction", [0.1, 0.3, 0.5])], fork_point="end of compaction")
        self.assertPlots(self.path("s"), NEW_RUN_FIGURES | {"sweep_vs_particles_friction"})
        seen = self.sweep_texts(self.path("s"))
        self.assertIn("particles.friction (1)", seen["sweep_vs_particles_friction"]["texts"])
        self.assertIn("mean ± standard deviation over 3 seeds",
                      seen["sweep_vs_particles_friction"]["legend"])
        curves = seen["stress_strain"]["legend"]
        self.assertNotIn("without vibration", curves)  # the base is no comparison for another friction
        self.assertIn("particles.friction = 0.3", curves)
        self.assertEqual(curves.count("point A"), 1)

    def test_a_two_key_grid(self):
        write_sweep(self.path("s"), [("compaction.pressure", [20e3, 40e3]),
                                     ("vibration.amplitude", [0.061, 0.3, 1.47])],
                    seeds=(1,), fork_point="start")
        self.assertPlots(self.path("s"), NEW_RUN_FIGURES | {"sweep_vs_compaction_pressure",
                                                            "sweep_vs_vibration_amplitude"})
        seen = self.sweep_texts(self.path("s"))
        by_amplitude = seen["sweep_vs_vibration_amplitude"]
        self.assertIn("compaction.pressure = 20000 Pa", by_amplitude["legend"])
        self.assertIn("compaction.pressure = 40000 Pa", by_amplitude["legend"])
        self.assertEqual(set(by_amplitude["xscales"]), {"log"})  # 1.47 / 0.061 > 20
        by_pressure = seen["sweep_vs_compaction_pressure"]
        self.assertEqual(set(by_pressure["xscales"]), {"linear"})
        self.assertIn("compaction.pressure (Pa)", by_pressure["texts"])
        for amplitude in ("0.061", "0.3", "1.47"):
            self.assertIn(f"vibration.amplitude = {amplitude} 1/s", by_pressure["legend"])

    def test_a_zip_names_the_keys_moving_along(self):
        write_sweep(self.path("s"), [("vibration.amplitude", [0.3, 0.735, 1.47]),
                                     ("vibration.frequency", [50.0, 125.0, 250.0])], layout="zip",
                    seeds=(1, 2))
        self.assertPlots(self.path("s"), NEW_RUN_FIGURES | {"sweep_vs_vibration_amplitude",
                                                            "sweep_vs_vibration_frequency"})
        seen = self.sweep_texts(self.path("s"))
        texts = seen["sweep_vs_vibration_amplitude"]["texts"]
        self.assertIn("vibration.frequency (Hz)", texts)  # the top axis
        for frequency in ("50", "125", "250"):
            self.assertIn(frequency, texts)
        self.assertIn("without vibration", seen["stress_strain"]["legend"])  # forked at A: the base compares

    def test_a_categorical_key(self):
        write_sweep(self.path("s"), [("vibration.axis", ["x", "y", "z"])], seeds=(1,))
        self.assertPlots(self.path("s"), NEW_RUN_FIGURES | {"sweep_vs_vibration_axis"})
        seen = self.sweep_texts(self.path("s"))["sweep_vs_vibration_axis"]
        for axis in ("x", "y", "z"):
            self.assertIn(axis, seen["texts"])
        self.assertIn("vibration.axis", seen["texts"])  # no unit: no "()"
        self.assertIn("one seed", seen["legend"])

    def test_an_old_amplitude_sweep_gives_exactly_the_old_figures(self):
        write_sweep(self.path("s"), [("A_v", [0.3, 0.735, 1.47])], legacy=True)
        self.assertPlots(self.path("s"), OLD_RUN_FIGURES | {"delta_phi_vs_amplitude"}, quiet=True)

    def test_a_new_frequency_sweep_keeps_the_old_figure_name(self):
        write_sweep(self.path("s"), [("vibration.frequency", [50.0, 125.0])], vary="frequency", seeds=(1, 2))
        self.assertPlots(self.path("s"), NEW_RUN_FIGURES | {"delta_phi_vs_frequency",
                                                            "sweep_vs_vibration_frequency"})


def write_study(path, drop_frequency_case=4, extra_sweep=False):
    """A study: an amplitude sweep (3 values x 3 seeds, complete) and a
    frequency sweep (2 values x 3 seeds, one case missing)."""
    os.makedirs(path)
    write_sweep(os.path.join(path, "amplitude"), [("vibration.amplitude", [0.3, 0.735, 1.47])],
                vary="amplitude")
    write_sweep(os.path.join(path, "frequency"), [("vibration.frequency", [62.5, 250.0])], vary="frequency",
                drop=(drop_frequency_case,))
    sweeps = [{"name": "amplitude", "dir": "amplitude", "title": "Δφ against A_v at f_v = 125 Hz"},
              {"name": "frequency", "dir": "frequency", "title": "Δφ against f_v at constant A_d"}]
    if extra_sweep:
        sweeps.append({"name": "friction", "dir": "friction", "title": "not run yet"})
    study = {"title": "Vibration-induced weakening: the study of docs/model.md sections 5-6", "config": "configs/study.toml",
             "sweeps": sweeps,
             "reference": {"vibrated": "amplitude/case-1", "novib": "amplitude/seed-1/base"},
             "seeds": [1, 2, 3], "wall_seconds": 123.4, "jobs": 2}
    with open(os.path.join(path, "study.json"), "w") as f:
        json.dump(study, f)


class StudyReport(FigureChecks):
    def test_the_report_of_a_partial_study(self):
        study = self.path("study")
        write_study(study, extra_sweep=True)
        result = run_script(STUDY_REPORT, study)
        self.assertEqual(result.returncode, 0, result.stderr)
        with open(os.path.join(study, "report.md")) as f:
            report = f.read()
        figures = os.path.join(study, "figures")
        expected = set(NEW_RUN_FIGURES)
        expected |= {f"amplitude_{n}" for n in NEW_RUN_FIGURES | {"delta_phi_vs_amplitude",
                                                                   "sweep_vs_vibration_amplitude"}}
        expected |= {f"frequency_{n}" for n in NEW_RUN_FIGURES | {"delta_phi_vs_frequency",
                                                                   "sweep_vs_vibration_frequency"}}
        self.assertEqual(figure_names(study), expected)
        for name in expected:
            self.assertFigure(figures, name)
        links = re.findall(r"!\[[^\]]+\]\(([^)]+)\)", report)
        linked = {os.path.splitext(os.path.basename(urllib.parse.unquote(link)))[0] for link in links}
        self.assertEqual(linked, expected)
        for link in links:
            self.assertFalse(os.path.isabs(link))
            self.assertTrue(os.path.isfile(os.path.join(study, urllib.parse.unquote(link))), link)

        self.assertTrue(report.startswith("# Vibration-induced weakening: the study of docs/model.md sections 5-6\n"))
        self.assertIn("seeds 1, 2, 3", report)
        self.assertIn("15 cases, 14 finished", report)
        self.assertIn("2 parallel jobs", report)
        self.assertIn("Wall time 2.06 min", report)
        # The amplitude sweep: point i has delta_phi -(1 + i) ± 1.5, phi_A 14 ± 0.5,
        # delta_eps_v (0.07 + 0.01 i) ± 0.02 %.
        for i, amplitude in enumerate(("0.3", "0.735", "1.47")):
            spread = f"{-(1 + i):.1f} ± 1.5 | 14.00 ± 0.50 | {0.07 + 0.01 * i:.3f} ± 0.020"
            row = f"| {amplitude} | 3 | {spread} |"
            self.assertIn(row, report)
        # The frequency sweep lost case 4 (seed 3, point 0): two seeds left there, offsets -1 and 0.
        self.assertIn("5 of 6 cases finished; missing: case 4 (seed 3).", report)
        self.assertIn("| 62.5 | 2 | -1.8 ± 1.1 | 13.75 ± 0.35 |", report)  # mean of -2.5, -1; of 13.5, 14
        self.assertIn("| 250 | 3 | -2.0 ± 1.5 | 14.00 ± 0.50 |", report)
        self.assertIn("`friction` not run", report)
        self.assertIn("Not run: `friction` does not exist.", report)
        # The reference: case 1 is seed 1 at the middle amplitude, delta_phi = -2 - 1.5, phi_A = 13.5.
        reference = report[report.index("## The reference run"):report.index("## Sweep")]
        self.assertIn("| Δφ (°) | -3.5 | -2.0 ± 1.5 |", reference)
        self.assertIn("| φ_A (°) | 13.5 | 14.00 ± 0.50 |", reference)
        self.assertIn("mean ± std over 3 seeds", reference)
        self.assertIn("without vibration: `amplitude/seed-1/base`", reference)

    def test_a_study_with_nothing_finished_still_reports(self):
        study = self.path("study")
        os.makedirs(os.path.join(study, "amplitude"))
        with open(os.path.join(study, "study.json"), "w") as f:
            json.dump({"title": "T", "sweeps": [{"name": "amplitude", "dir": "amplitude", "title": "A"}],
                       "reference": {"vibrated": "amplitude/case-5", "novib": "amplitude/seed-1/base"},
                       "seeds": [1]}, f)
        result = run_script(STUDY_REPORT, study)
        self.assertEqual(result.returncode, 0, result.stderr)
        with open(os.path.join(study, "report.md")) as f:
            report = f.read()
        self.assertIn("`amplitude/case-5` has no results yet", report)
        self.assertIn("No case has finished yet.", report)


class ProgramPoints(unittest.TestCase):
    """A test program's points on the stress-strain figure: each vibration's
    point B at its window means, each recovery where the resumed shear's
    start strain plus its recovery strain puts it; the reference's B at its
    last strain, as before."""

    def test_each_stage_point_is_placed_where_its_summary_says(self):
        if SCRIPTS not in sys.path:
            sys.path.insert(0, SCRIPTS)
        import plot_run

        class Program:
            summary = {"sigma_z_A": 90e3, "sigma_z_B": 70e3,
                       "program": ["compaction", "shear", "vibration", "rest", "vibration 2", "shear 2"],
                       "stages": {"compaction": {}, "shear": {},
                                  "vibration": {"eps_z_B": -0.021, "sigma_z_B": 60e3},
                                  "rest": {"eps_z_end": -0.022},
                                  "vibration 2": {"eps_z_B": -0.0225, "sigma_z_B": 70e3, "eps_z_end": -0.023},
                                  "shear 2": {"recovery_strain": 0.004}}}
        self.assertEqual(plot_run.points_b(Program()), [(2.1, 60e3), (2.25, 70e3)])
        ((x, y),) = plot_run.recoveries(Program())
        self.assertAlmostEqual(x, 100.0 * (0.023 + 0.004))
        self.assertEqual(y, 90e3)
        # A shear that never got back to A's (null) has no point.
        Program.summary["stages"]["shear 2"]["recovery_strain"] = None
        self.assertEqual(plot_run.recoveries(Program()), [])

        class Reference:
            summary = {"sigma_z_B": 70e3, "stages": {}}
            series = {"phase": np.array([1, 2, 3, 3]), "eps_z": np.array([0.0, -0.01, -0.02, -0.0203])}
        self.assertEqual(plot_run.points_b(Reference()), [(100.0 * 0.0203, 70e3)])

    def test_a_program_sweeps_stage_results_are_in_its_report_table(self):
        if SCRIPTS not in sys.path:
            sys.path.insert(0, SCRIPTS)
        import plot_sweep
        import study_report

        class ProgramSweep:
            keys = ["stage.3.amplitude"]
            cases = {"stage.3.amplitude": np.array([0.5, 0.5, 1.1, 1.1]), "seed": np.array([1, 2, 1, 2]),
                     "delta_phi_deg": np.array([-2.0, -3.0, -4.0, -6.0]),
                     "phi_A_deg": np.array([14.0, 14.0, 14.0, 14.0]),
                     "delta_eps_v": np.array([0.0, 0.0, 0.0, 0.0]),
                     "shear_2_recovery_strain": np.array([0.001, 0.003, np.nan, np.nan]),
                     "vibration_phi_B_deg": np.array([12.0, 11.0, 10.0, 8.0])}

            def unit(self, key):
                return ""

            def points(self):
                return plot_sweep.group_cases(self.cases, self.keys)

        self.assertEqual(plot_sweep.stage_results(ProgramSweep.cases),
                         ["vibration_phi_B_deg", "shear_2_recovery_strain"])
        header, _, first, second = study_report.sweep_table(ProgramSweep())
        self.assertIn("φB of vibration (°) mean ± std", header)
        self.assertIn("recovery strain of shear 2 (%) mean ± std", header)
        cells = [c.strip() for c in first.strip("|").split("|")]
        self.assertIn(study_report.mean_std(11.5, np.std([12.0, 11.0], ddof=1)), cells)
        self.assertIn(study_report.mean_std(0.2, 100.0 * np.std([0.001, 0.003], ddof=1)), cells)

    def test_the_vibration_figure_draws_the_last_vibration(self):
        if SCRIPTS not in sys.path:
            sys.path.insert(0, SCRIPTS)
        import plot_common

        class TwoVibrations:
            series = {"phase": np.array([1, 2, 3, 3, 4, 3, 3, 3, 2]),
                      "t": np.arange(9) * 0.5}
        during, t = plot_common.vibration_samples(TwoVibrations())
        self.assertEqual(list(np.flatnonzero(during)), [5, 6, 7])
        self.assertEqual(list(t), [0.0, 0.5, 1.0])

        # Two vibrations in a row share their phase: the program's steps part them.
        class BackToBack:
            series = {"phase": np.array([1, 2, 3, 3, 3, 3, 3]), "step": np.array([0, 10, 12, 14, 16, 18, 20]),
                      "t": np.arange(7) * 0.5}
            summary = {"program": ["compaction", "shear", "vibration", "vibration 2"],
                       "stages": {"compaction": {"steps": 5}, "shear": {"steps": 5},
                                  "vibration": {"steps": 4}, "vibration 2": {"steps": 6}}}
        during, t = plot_common.vibration_samples(BackToBack())
        self.assertEqual(list(np.flatnonzero(during)), [4, 5, 6])
        self.assertEqual(list(t), [0.0, 0.5, 1.0])


if __name__ == "__main__":
    unittest.main()
