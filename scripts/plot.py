#!/usr/bin/env python3
"""Figures of a vibrotriax run or sweep directory, as PNG and SVG in DIR/figures.

    scripts/plot.py RUN_DIR [--novib NOVIB_DIR]   # or: vibrotriax plot RUN_DIR ...
    scripts/plot.py SWEEP_DIR

Reads only results.h5, summary.json and sweep.h5 (needs matplotlib, h5py, numpy).

A run directory gives
  stress_strain   q against axial strain, with vibration and (from --novib, a run
                  of the same packing with vibration.enabled = false) without;
                  point A and the windowed mean at point B marked
  dilatancy       volumetric strain against axial strain, both curves
  vibration_time  sigma_z and eps_v against time during vibration, with the
                  moving-window mean
A sweep directory gives the same for its first seed (the base run is the curve
without vibration, every case of that seed one with vibration), and
  delta_phi_vs_amplitude or delta_phi_vs_frequency, with error bars (standard
  deviation over the seeds) when the sweep has several seeds.
"""

import argparse
import json
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import h5py  # noqa: E402

try:
    import tomllib  # Python 3.11+
except ImportError:  # pragma: no cover
    tomllib = None


class Run:
    """A run directory: its series, summary and the config it ran."""

    def __init__(self, path):
        self.path = path
        with h5py.File(os.path.join(path, "results.h5"), "r") as f:
            self.series = {name: f["series"][name][:] for name in f["series"]}
            config = f.attrs.get("config", "")
        self.config = parse_config(config.decode() if isinstance(config, bytes) else config)
        with open(os.path.join(path, "summary.json")) as f:
            self.summary = json.load(f)
        s = self.series
        # P from any sample: q = sigma_z - P.
        self.pressure = float(np.median(s["sigma_z"] - s["q"]))
        self.vibrated = bool(self.summary.get("vibration", True))

    def vibration(self, key, default):
        return self.config.get("vibration", {}).get(key, default)


def parse_config(text):
    if tomllib is not None:
        try:
            return tomllib.loads(text)
        except Exception:  # noqa: BLE001 - fall back to the simple reader
            pass
    config, section = {}, None
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if m := re.fullmatch(r"\[(\w+)\]", line):
            section = config.setdefault(m.group(1), {})
        elif (m := re.fullmatch(r"(\w+)\s*=\s*(.+)", line)) and section is not None:
            value = m.group(2).strip()
            try:
                section[m.group(1)] = float(value)
            except ValueError:
                section[m.group(1)] = value.strip('"') if value not in ("true", "false") else value == "true"
    return config


def moving_mean(t, y, window):
    """Trailing mean over (t - window, t]; NaN until a full window is available."""
    c = np.concatenate([[0.0], np.cumsum(y)])
    first = np.searchsorted(t, t - window, side="right")
    i = np.arange(len(t))
    mean = (c[i + 1] - c[first]) / (i + 1 - first)
    mean[t - t[0] < window * (1 - 1e-9)] = np.nan
    return mean


def save(fig, out_dir, name, written):
    os.makedirs(out_dir, exist_ok=True)
    fig.tight_layout()
    for ext in ("png", "svg"):
        path = os.path.join(out_dir, f"{name}.{ext}")
        fig.savefig(path, dpi=150)
        written.append(path)
    plt.close(fig)


def after_compaction(run, key):
    """A series from the start of the shear: strains are measured from there."""
    return run.series[key][run.series["phase"] >= 2]


def axial_percent(run):
    return -100.0 * after_compaction(run, "eps_z")  # compression positive, as usually plotted


def stress_strain(vibrated, novib, out_dir, written):
    """q and eps_v against axial strain: with vibration, without, point A and point B."""
    for quantity, name, ylabel in (
        ("q", "stress_strain", "deviatoric stress q = σz − P (kPa)"),
        ("eps_v", "dilatancy", "volumetric strain εv (%)   (< 0: contraction)"),
    ):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        scale = 1e-3 if quantity == "q" else 100.0
        if novib is not None:
            ax.plot(axial_percent(novib), after_compaction(novib, quantity) * scale, color="0.25", lw=1.4,
                    label="without vibration")
        cmap = plt.get_cmap("viridis")
        for k, run in enumerate(vibrated):
            color = cmap(k / max(1, len(vibrated) - 1)) if len(vibrated) > 1 else "tab:red"
            label = (f"A_v = {run.vibration('amplitude', 0):.3g} 1/s, "
                     f"f_v = {run.vibration('frequency', 0):.3g} Hz")
            ax.plot(axial_percent(run), after_compaction(run, quantity) * scale, color=color, lw=0.6,
                    label=label)
        reference = vibrated[0] if vibrated else novib
        summary = reference.summary
        eps_a = -100.0 * summary["eps_z_A"]
        if quantity == "q":
            ax.plot(eps_a, (summary["sigma_z_A"] - reference.pressure) * scale, "o", ms=8,
                    mfc="none", mec="k", mew=1.5, label="point A", zorder=5)
            for k, run in enumerate(vibrated):
                ax.plot(axial_percent(run)[-1], (run.summary["sigma_z_B"] - run.pressure) * scale,
                        "s", ms=7, mfc="none", mec="k", mew=1.2, zorder=5,
                        label="point B (windowed mean)" if k == 0 else None)
        else:
            ax.plot(eps_a, 100.0 * summary["eps_v_A"], "o", ms=8, mfc="none", mec="k", mew=1.5,
                    label="point A", zorder=5)
        ax.set_xlabel("axial strain −εz (%)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        save(fig, out_dir, name, written)


def vibration_time(run, out_dir, written):
    """sigma_z and eps_v during the vibration, with the moving-window mean of point B."""
    s = run.series
    during = s["phase"] == 3
    if during.sum() < 3:
        return
    t = s["t"][during] - s["t"][during][0]
    window = run.vibration("window_periods", 10.0) / run.vibration("frequency", 125.0)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, key, scale, label in ((top, "sigma_z", 1e-3, "axial stress σz (kPa)"),
                                  (bottom, "eps_v", 100.0, "volumetric strain εv (%)")):
        y = s[key][during] * scale
        ax.plot(t, y, color="tab:blue", lw=0.5, label=key.replace("_", " "))
        ax.plot(t, moving_mean(t, y, window), color="k", lw=1.8,
                label=f"moving mean over {window * 1e3:.3g} ms")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    top.axhline(run.summary["sigma_z_B"] * 1e-3, color="tab:red", ls="--", lw=1,
                label="point B: mean over the last window")
    top.legend(fontsize=8, loc="best")
    top.set_title(f"A_v = {run.vibration('amplitude', 0):.3g} 1/s, "
                  f"f_v = {run.vibration('frequency', 0):.3g} Hz")
    bottom.set_xlabel("time since the start of vibration (s)")
    save(fig, out_dir, "vibration_time", written)


def sweep_figures(sweep_dir, out_dir, written):
    with h5py.File(os.path.join(sweep_dir, "sweep.h5"), "r") as f:
        vary = f.attrs.get("vary", "amplitude")
        vary = vary.decode() if isinstance(vary, bytes) else vary
        cases = {name: f["cases"][name][:] for name in f["cases"]}
        stats = {name: f["stats"][name][:] for name in f["stats"]} if "stats" in f else None
    if len(cases["case"]) == 0:
        return cases
    key, unit, label = (("A_v", "1/s", "strain-rate amplitude A_v (1/s)") if vary == "amplitude"
                        else ("f_v", "Hz", "frequency f_v (Hz)"))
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
    save(fig, out_dir, f"delta_phi_vs_{vary}", written)
    return cases


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", help="a run directory (results.h5) or a sweep directory (sweep.h5)")
    parser.add_argument("--novib", help="a run without vibration of the same packing")
    args = parser.parse_args()
    out_dir = os.path.join(args.dir, "figures")
    written = []
    novib = Run(args.novib) if args.novib else None
    if os.path.exists(os.path.join(args.dir, "sweep.h5")):
        cases = sweep_figures(args.dir, out_dir, written)
        if len(cases["case"]) > 0:
            seed = int(cases["seed"][0])
            base = os.path.join(args.dir, f"seed-{seed}", "base")
            if novib is None and os.path.exists(os.path.join(base, "summary.json")):
                novib = Run(base)
            runs = [Run(os.path.join(args.dir, f"case-{int(k)}"))
                    for k, s in zip(cases["case"], cases["seed"]) if int(s) == seed]
            stress_strain(runs, novib, out_dir, written)
            vibration_time(runs[len(runs) // 2], out_dir, written)
    elif os.path.exists(os.path.join(args.dir, "results.h5")):
        run = Run(args.dir)
        if run.vibrated:
            stress_strain([run], novib, out_dir, written)
            vibration_time(run, out_dir, written)
        else:  # a run without vibration alone
            stress_strain([], run, out_dir, written)
    else:
        print(f"error: {args.dir} holds neither results.h5 nor sweep.h5", file=sys.stderr)
        return 2
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
