#!/usr/bin/env python3
"""Figures of a vibrotriax run or sweep directory, as PNG and SVG in DIR/figures.

    scripts/plot.py RUN_DIR [--novib NOVIB_DIR]   # or: vibrotriax plot RUN_DIR ...
    scripts/plot.py SWEEP_DIR

Reads only results.h5, summary.json and sweep.h5 (needs matplotlib, h5py, numpy).
The figures live in plot_run.py (one run) and plot_sweep.py (a sweep), next
to this file; study_report.py uses them for a whole study.

A run directory gives
  stress_strain        q against axial strain, with vibration and (from --novib, a
                       run of the same packing with vibration.enabled = false)
                       without; point A and the windowed mean at point B marked
  dilatancy            volumetric strain against axial strain, both curves
  vibration_time       sigma_z and eps_v against time during vibration, with the
                       moving-window mean
  micromechanics_time  sigma_z, fabric and force-fabric anisotropy (all, strong,
                       weak), sliding fraction and mechanical coordination with
                       the rattler fraction, during vibration
  energy_stages        per stage, the boundary work beside the stacked sinks
                       (kinetic, elastic, viscous, friction, damping) and the
                       closure error
  dynamic_response     per vibration period: dynamic modulus, loss factor and
                       the mean sigma_z
The last three only when results.h5 / summary.json hold their data (newer runs).

A sweep directory gives
  delta_phi_vs_amplitude or delta_phi_vs_frequency (sweeps with vary =
  "amplitude" / "frequency"), with error bars (standard deviation over the
  seeds) when the sweep has several seeds;
  sweep_vs_<key> (key with '.' as '_') for each varied key of a sweep that names
  them (sweep.h5 attribute varied_keys): delta_phi, phi_A and delta_eps_v
  against the key;
  stress_strain and dilatancy with one curve per case of the first seed (and
  its base run without vibration when the cases fork at point A), and the
  run figures above of that seed's middle case.
"""

import argparse
import os
import sys

from plot_common import Output, Run, labelled, value_text
from plot_run import run_figures
from plot_sweep import sweep_figures, matching

# What study_report.py uses through this module.
__all__ = ["Output", "Run", "labelled", "value_text", "run_figures", "sweep_figures", "matching"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", help="a run directory (results.h5) or a sweep directory (sweep.h5)")
    parser.add_argument("--novib", help="a run without vibration of the same packing")
    args = parser.parse_args()
    out = Output(os.path.join(args.dir, "figures"))
    novib = Run(args.novib) if args.novib else None
    if os.path.exists(os.path.join(args.dir, "sweep.h5")):
        sweep_figures(args.dir, out, novib)
    elif os.path.exists(os.path.join(args.dir, "results.h5")):
        run_figures(Run(args.dir), novib, out)
    else:
        print(f"error: {args.dir} holds neither results.h5 nor sweep.h5", file=sys.stderr)
        return 2
    for path in out.written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
