"""The figures of a sweep directory (sweep.h5, case-<k>/, seed-<s>/base/).

A sweep varies any config keys, named in sweep.h5's root attribute
`varied_keys`, either as a grid (every combination) or a zip (all keys
together, element by element). Files written before that attribute existed
vary A_v ("amplitude") or f_v ("frequency") and keep their one old figure.
"""

import os
import sys

import numpy as np
import h5py

from plot_common import Run, plt, read_group, save, text, value_text, labelled
from plot_common import stage_result_label, stage_results
from plot_run import stress_strain, vibrated_run_figures

# The column an old sweep (no varied_keys) varies, by its `vary` attribute.
LEGACY_KEYS = {"amplitude": "A_v", "frequency": "f_v"}

# The three results of a sweep_vs_<key> figure: (result, scale, y label).
SWEEP_PANELS = (("delta_phi_deg", 1.0, "Δφ = φB − φA (°)"),
                ("phi_A_deg", 1.0, "φA (°)"),
                ("delta_eps_v", 100.0, "Δεv = εv,B − εv,A (%)"))

RESULTS = ("phi_A_deg", "phi_B_deg", "delta_phi_deg", "eps_v_A", "eps_v_B", "delta_eps_v",
           "permanent_axial_strain", "permanent_volumetric_strain", "wall_seconds")


class Sweep:
    """sweep.h5 of a sweep directory: the finished cases, one row per parameter
    point (`points`), what varies and where the cases start."""

    def __init__(self, path):
        self.path = path
        with h5py.File(os.path.join(path, "sweep.h5"), "r") as f:
            attrs = {name: text(value) for name, value in f.attrs.items()}
            self.cases, self.units = read_group(f["cases"])
            self.stats = read_group(f["stats"])[0] if "stats" in f else None
        self.vary = attrs.get("vary", "amplitude")
        self.legacy = "varied_keys" not in attrs
        if self.legacy:
            self.keys = [LEGACY_KEYS[self.vary]] if self.vary in LEGACY_KEYS else []
        else:
            self.keys = [key.strip() for key in attrs["varied_keys"].splitlines() if key.strip()]
        self.layout = attrs.get("layout", "grid")
        self.fork_point = attrs.get("fork_point", "point A")  # the only fork before the attribute

    def finished(self):
        return len(self.cases.get("case", [])) > 0

    def points(self):
        """One row per parameter point: the varied keys, `seeds`, and the mean and
        sample standard deviation of each result; sweep.h5's stats when it has
        them (several seeds), else the same computed from the cases."""
        if self.stats is not None and all(key in self.stats for key in self.keys + ["seeds"]):
            return self.stats
        return group_cases(self.cases, self.keys)

    def rows_of_seed(self, seed):
        return [i for i, s in enumerate(self.cases["seed"]) if int(s) == seed]

    def case_label(self, i):
        """A case as its varied keys' values, for a legend."""
        return ", ".join(f"{key} = {value_text(self.cases[key][i], self.unit(key))}" for key in self.keys)

    def unit(self, key):
        return self.units.get(key, "")


def matching(table, keys, values):
    """The rows of a table whose keys hold these values. Exact equality: the
    values of one parameter point are copies of one number for every seed."""
    mask = np.ones(len(next(iter(table.values()))), dtype=bool)
    for key, value in zip(keys, values):
        mask &= np.asarray(table[key] == value, dtype=bool)
    return mask


def distinct(table, keys):
    """The distinct value tuples of these keys, in order of first appearance
    (the order of the sweep file, since cases are numbered in it)."""
    n = len(next(iter(table.values())))
    return list(dict.fromkeys(tuple(table[key][i] for key in keys) for i in range(n)))


def group_cases(cases, keys):
    """The stats group's layout computed from the cases: for a single seed, or
    a stats group that lacks a column."""
    groups = distinct(cases, keys)
    points = {key: np.array([g[j] for g in groups], dtype=cases[key].dtype) for j, key in enumerate(keys)}
    masks = [matching(cases, keys, g) for g in groups]
    points["seeds"] = np.array([m.sum() for m in masks])
    for result in list(RESULTS) + stage_results(cases):
        if result in cases:
            values = [cases[result][m] for m in masks]
            points[f"{result}_mean"] = np.array([v.mean() for v in values])
            points[f"{result}_std"] = np.array([v.std(ddof=1) if len(v) > 1 else np.nan for v in values])
    return points


class KeyAxis:
    """The x axis of one varied key: categorical for strings (in the sweep
    file's order), logarithmic for positive values spanning more than a
    factor 20, linear otherwise."""

    def __init__(self, key, values, unit):
        self.key, self.unit = key, unit
        self.categories = (list(dict.fromkeys(text(v) for v in values))
                           if np.asarray(values).dtype.kind in "OUSb" else None)
        numbers = None if self.categories else np.asarray(values, dtype=float)
        self.log = bool(numbers is not None and numbers.min() > 0 and numbers.max() > 20 * numbers.min())

    def x(self, values):
        if self.categories is not None:
            return np.array([self.categories.index(text(v)) for v in values], dtype=float)
        return np.asarray(values, dtype=float)

    def decorate(self, ax, values):
        """Label and scale the axis; a log axis gets its ticks at the swept
        values, since a decade or two holds too few labelled ticks to read them."""
        ax.set_xlabel(labelled(self.key, self.unit))
        if self.log:
            ax.set_xscale("log")
            ticks = sorted(set(self.x(values)))
            if len(ticks) <= 12:
                ax.set_xticks(ticks, [value_text(v) for v in ticks])
                ax.minorticks_off()
        if self.categories is not None:
            ax.set_xticks(range(len(self.categories)), self.categories)
            ax.set_xlim(-0.5, len(self.categories) - 0.5)


def lines_of(sweep, points, key):
    """What each line of a sweep_vs_<key> panel shows: in a grid, one line per
    combination of the other keys; otherwise (one key, or a zip where the
    others move along) one line of the means. Each: (label, color, point rows, case rows)."""
    others = [k for k in sweep.keys if k != key]
    if sweep.layout != "grid" or not others:
        seeds = int(np.max(points["seeds"]))
        label = "one seed" if seeds == 1 else f"mean ± standard deviation over {seeds} seeds"
        return [(label, "tab:red", np.ones(len(points[key]), bool), np.ones(len(sweep.cases[key]), bool))]
    colors = plt.get_cmap("tab10")
    return [(", ".join(f"{o} = {value_text(v, sweep.unit(o))}" for o, v in zip(others, values)),
             colors(k % 10), matching(points, others, values), matching(sweep.cases, others, values))
            for k, values in enumerate(distinct(points, others))]


def fixed_text(sweep):
    """The vibration parameters that stay constant over the sweep, for a title."""
    fixed = []
    for name in ("A_v", "f_v", "A_d"):
        values = sweep.cases.get(name)
        if name not in sweep.keys and values is not None and np.allclose(values, values[0], rtol=1e-9):
            fixed.append(f"{name} = {value_text(values[0], sweep.unit(name))}")
    return ", ".join(fixed)


def zip_top_axis(ax, axis, points, key, others, units):
    """A zip varies the other keys with this one: name their values on a top
    axis at the same positions."""
    top = ax.twiny()
    if axis.log:
        top.set_xscale("log")
    top.set_xlim(ax.get_xlim())
    top.set_xticks(axis.x(points[key]),
                   [" / ".join(value_text(points[o][i]) for o in others) for i in range(len(points[key]))],
                   fontsize=7)
    top.minorticks_off()
    top.set_xlabel(" / ".join(labelled(o, units(o)) for o in others), fontsize=8)


def sweep_vs_key(sweep, key, out):
    """delta_phi, phi_A and delta_eps_v against one varied key: each seed's
    points and the mean ± standard deviation over the seeds."""
    points = sweep.points()
    axis = KeyAxis(key, sweep.cases[key], sweep.unit(key))
    lines = lines_of(sweep, points, key)
    grey = len(lines) == 1
    fig, axes = plt.subplots(3, 1, figsize=(7, 8.5), sharex=True)
    for ax, (result, scale, ylabel) in zip(axes, SWEEP_PANELS):
        for label, color, point_rows, case_rows in lines:
            ax.plot(axis.x(sweep.cases[key][case_rows]), sweep.cases[result][case_rows] * scale, ".",
                    color="0.6" if grey else color, alpha=1.0 if grey else 0.45,
                    label="each seed" if grey else None)
            x = axis.x(points[key][point_rows])
            order = np.argsort(x, kind="stable")
            std = np.nan_to_num(points[f"{result}_std"][point_rows][order])
            ax.errorbar(x[order], points[f"{result}_mean"][point_rows][order] * scale, yerr=std * scale,
                        fmt="o" if axis.categories else "o-", ms=4, capsize=3, color=color, label=label)
        if result != "phi_A_deg":
            ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axis.decorate(axes[-1], sweep.cases[key])
    axes[0].legend(fontsize=7, loc="best")
    others = [k for k in sweep.keys if k != key]
    fixed = fixed_text(sweep)
    title = f"results against {key}" + (f" ({fixed})" if fixed else "")
    if sweep.layout == "zip" and others:
        zip_top_axis(axes[0], axis, points, key, others, sweep.unit)
        title += f"; together with {', '.join(others)} (top axis)"
    axes[0].set_title(title, fontsize=9)
    save(fig, out, f"sweep_vs_{key.replace('.', '_')}")


def stages_vs_key(sweep, key, out):
    """A test program's results by stage against one varied key, a panel each:
    each vibration's phi_B, each resumed shear's recovery strain."""
    names = stage_results(sweep.cases)
    if not names:
        return
    points = sweep.points()
    axis = KeyAxis(key, sweep.cases[key], sweep.unit(key))
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 2.6 * len(names) + 0.6), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        ylabel, scale = stage_result_label(name)
        ax.plot(axis.x(sweep.cases[key]), sweep.cases[name] * scale, ".", color="0.6", label="each seed")
        if f"{name}_mean" in points:
            x = axis.x(points[key])
            order = np.argsort(x, kind="stable")
            ax.errorbar(x[order], points[f"{name}_mean"][order] * scale,
                        yerr=np.nan_to_num(points[f"{name}_std"][order]) * scale,
                        fmt="o" if axis.categories else "o-", ms=4, capsize=3, color="tab:red",
                        label="mean ± standard deviation over the seeds")
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
    axis.decorate(axes[-1, 0], sweep.cases[key])
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[0, 0].set_title(f"the test program's stages against {key}", fontsize=9)
    save(fig, out, f"sweep_stages_vs_{key.replace('.', '_')}")


def delta_phi_legacy(sweep, out):
    """The study's own figure (docs/model.md section 6), unchanged: delta_phi against A_v or f_v."""
    cases, stats, vary = sweep.cases, sweep.stats, sweep.vary
    key, label = (("A_v", "strain-rate amplitude A_v (1/s)") if vary == "amplitude"
                  else ("f_v", "frequency f_v (Hz)"))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if stats is not None:
        ax.plot(cases[key], cases["delta_phi_deg"], ".", color="0.6", label="each seed")
        order = np.argsort(stats[key])
        ax.errorbar(stats[key][order], stats["delta_phi_deg_mean"][order],
                    yerr=np.nan_to_num(stats["delta_phi_deg_std"][order]), fmt="o-", capsize=4,
                    color="tab:red", label="mean ± standard deviation over the seeds")
    else:
        order = np.argsort(cases[key])
        ax.plot(cases[key][order], cases["delta_phi_deg"][order], "o-", color="tab:red")
    fixed = (f"f_v = {cases['f_v'][0]:.4g} Hz" if vary == "amplitude"
             else f"A_d = {cases['A_d'][0]:.3g}")
    ax.set_title(f"strength change after vibration ({fixed})")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel(label)
    ax.set_ylabel("Δφ = φB − φA (°)")
    ax.grid(alpha=0.3)
    if stats is not None:
        ax.legend(fontsize=8)
    save(fig, out, f"delta_phi_vs_{vary}")


def with_its_shear(sweep, seed, run):
    """A case that forked at its own point A (a sweep from the end of compaction
    that also varies the vibration: seed-<s>/point-A-<hash>) holds the vibration
    alone; its shear is put before it, found as the shared run whose last row is
    the case's first, the same state sampled twice."""
    s = run.series
    if sweep.fork_point != "the end of compaction" or (s["phase"] != 3).sum() > 1:
        return run
    seed_dir = os.path.join(sweep.path, f"seed-{seed}")
    for name in sorted(os.listdir(seed_dir)) if os.path.isdir(seed_dir) else []:
        path = os.path.join(seed_dir, name)
        if not name.startswith("point-A-") or not os.path.exists(os.path.join(path, "results.h5")):
            continue
        shear = Run(path)
        if shear.series["t"][-1] == s["t"][0] and shear.series["sigma_z"][-1] == s["sigma_z"][0]:
            run.series = {k: np.concatenate([shear.series[k], v]) if k in shear.series else v
                          for k, v in s.items()}
            break
    return run


def first_seed_runs(sweep):
    """The first seed's cases as runs, with their legend labels (None: the old
    A_v, f_v labels); a case listed in sweep.h5 whose directory is gone is skipped."""
    seed = int(sweep.cases["seed"][0])
    rows = [i for i in sweep.rows_of_seed(seed)
            if os.path.exists(os.path.join(sweep.path, f"case-{int(sweep.cases['case'][i])}", "results.h5"))]
    runs = [with_its_shear(sweep, seed, Run(os.path.join(sweep.path, f"case-{int(sweep.cases['case'][i])}")))
            for i in rows]
    labels = None if sweep.legacy else [sweep.case_label(i) for i in rows]
    return runs, labels


def sweep_figures(sweep_dir, out, novib=None):
    """Every figure of a sweep directory; returns the Sweep.

    The first seed's cases are drawn as stress-strain curves. Cases forked at
    point A share compaction and shear with the seed's base run, which is then the curve
    without vibration; cases forked earlier are complete runs of their own
    packing or friction, so no base run compares with them (an explicit
    novib is still drawn)."""
    sweep = Sweep(sweep_dir)
    if not sweep.finished():
        return sweep
    if sweep.vary in LEGACY_KEYS:
        delta_phi_legacy(sweep, out)
    if not sweep.legacy:
        for key in sweep.keys:
            if key in sweep.cases:
                sweep_vs_key(sweep, key, out)
                stages_vs_key(sweep, key, out)
            else:
                print(f"warning: {sweep_dir}/sweep.h5 has no column for the varied key {key}",
                      file=sys.stderr)
    runs, labels = first_seed_runs(sweep)
    if not runs:
        return sweep
    base = os.path.join(sweep_dir, f"seed-{int(sweep.cases['seed'][0])}", "base")
    # A test program's base stops at A: it is no curve without vibration.
    if novib is None and sweep.fork_point == "point A" and os.path.exists(os.path.join(base, "summary.json")):
        novib = Run(base)
        if novib.summary.get("status") != "completed":
            novib = None
    stress_strain(runs, novib, out, labels)
    vibrated_run_figures(runs[len(runs) // 2], out)
    return sweep
