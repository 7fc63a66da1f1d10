#!/usr/bin/env python3
"""The report of a `vibrotriax study` directory: every figure and a Markdown summary.

    scripts/study_report.py DIR

DIR/study.json names the title, the config, the sweeps ({name, dir, title},
dir relative to DIR, each a normal sweep directory), the reference run pair
({vibrated, novib}, paths relative to DIR), the seeds, the wall time and the
number of parallel jobs. Writes into DIR/figures the reference run's figures
(as plot.py names them) and each sweep's (prefixed "<name>_"), the collapse
figure of every case against the field's variables (collapse.py), and
DIR/report.md with the figures inline by relative path. A partial study (cases missing or
still running) is reported as far as it goes, naming what is missing.
"""

import csv
import json
import math
import os
import re
import sys
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot  # noqa: E402 - plot.py lives beside this file
import collapse  # noqa: E402 - beside this file too
import modulus  # noqa: E402 - beside this file too
import plot_common  # noqa: E402 - beside this file too

import numpy as np  # noqa: E402

CAPTIONS = {
    "stress_strain": "Deviatoric stress against axial strain, with and without vibration",
    "dilatancy": "Volumetric strain against axial strain",
    "vibration_time": "Axial stress and volumetric strain during the vibration, with the moving-window mean",
    "micromechanics_time": "Fabric, sliding and coordination during the vibration",
    "energy_stages": "Energy ledger per stage: boundary work and where it went",
    "dynamic_response": "Dynamic modulus, loss factor and mean axial stress per vibration period",
    "delta_phi_vs_amplitude": "Δφ against the strain-rate amplitude A_v",
    "delta_phi_vs_frequency": "Δφ against the frequency f_v",
    "collapse": "Δφ of every case against each candidate variable, with the one-curve fit and its scatter",
}

# The results of the reference table: (label, summary key, scale).
REFERENCE_ROWS = (("φ_A (°)", "phi_A_deg", 1.0), ("φ_B (°)", "phi_B_deg", 1.0),
                  ("Δφ (°)", "delta_phi_deg", 1.0), ("ε_v at A (%)", "eps_v_A", 100.0),
                  ("ε_v at B (%)", "eps_v_B", 100.0), ("Δε_v (%)", "delta_eps_v", 100.0))

# The results of a sweep table: (label, result, scale).
SWEEP_COLUMNS = (("Δφ (°)", "delta_phi_deg", 1.0), ("φ_A (°)", "phi_A_deg", 1.0),
                 ("Δε_v (%)", "delta_eps_v", 100.0))


def significant(x, digits=4):
    """A single result: four significant digits say more than the physics knows already."""
    return f"{x:.{digits}g}" if math.isfinite(x) else "n/a"


def mean_std(mean, std):
    """mean ± std with the standard deviation to two significant digits and the
    mean to the same decimal place; the mean alone when there is no spread."""
    if not math.isfinite(std):
        return significant(mean)
    if std == 0:
        return f"{significant(mean)} ± 0"
    decimals = max(0, 1 - math.floor(math.log10(std)))
    return f"{mean:.{decimals}f} ± {std:.{decimals}f}"


def duration(seconds):
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"


def table(header, rows):
    """A Markdown table; '|' inside a cell (a string key's value) is escaped."""
    def line(cells):
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"
    return [line(header), line(["---"] * len(header))] + [line(r) for r in rows]


def figure_links(out, names, caption_of):
    """Markdown images of the figures written, by path relative to report.md."""
    return [f"![{caption_of(name)}](figures/{urllib.parse.quote(name)}.png)" for name in names] + [""]


def run_if_there(path):
    """A run directory's Run, or None while it has not written its results."""
    if all(os.path.exists(os.path.join(path, f)) for f in ("results.h5", "summary.json")):
        return plot.Run(path)
    return None


def expected_cases(sweep_dir):
    """The case list the sweep wrote before running (sweep-cases.csv: '#' comment
    lines, then a header with at least `case`), or None without one."""
    path = os.path.join(sweep_dir, "sweep-cases.csv")
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


class SweepResult:
    """One sweep of the study as far as it got: its finished cases (sweep.h5, or
    None), the cases it should have, and the figures made of it."""

    def __init__(self, study_dir, entry, figures_dir):
        self.entry = entry
        self.path = os.path.join(study_dir, entry["dir"])
        self.out = plot.Output(figures_dir, prefix=f"{entry['name']}_")
        self.sweep = None
        if os.path.exists(os.path.join(self.path, "sweep.h5")):
            self.sweep = plot.sweep_figures(self.path, self.out)
        self.expected = expected_cases(self.path) if os.path.isdir(self.path) else None

    def finished_cases(self):
        return [] if self.sweep is None else [int(k) for k in self.sweep.cases.get("case", [])]

    def missing(self):
        """The expected rows with no finished case; None when there is no case list."""
        if self.expected is None:
            return None
        done = set(self.finished_cases())
        return [row for row in self.expected if int(row["case"]) not in done]

    def case_count(self):
        return len(self.expected) if self.expected is not None else len(self.finished_cases())


def reference_spread(reference, sweeps):
    """The vibrated reference's parameter point over every seed of its sweep, as
    {result: (mean, std, n)}; empty when the reference is not a case of a
    finished sweep or its point has a single seed (then its values stand alone)."""
    match = re.fullmatch(r"(.*)/case-(\d+)", reference.replace(os.sep, "/").rstrip("/"))
    if match is None:
        return {}
    for swept in sweeps:
        sweep = swept.sweep
        if sweep is None or os.path.normpath(swept.entry["dir"]) != os.path.normpath(match.group(1)):
            continue
        rows = np.flatnonzero(sweep.cases["case"] == int(match.group(2)))
        if len(rows) == 0:
            return {}
        points = sweep.points()
        values = [sweep.cases[key][rows[0]] for key in sweep.keys]
        at = np.flatnonzero(plot.matching(points, sweep.keys, values))
        if len(at) == 0 or points["seeds"][at[0]] < 2:
            return {}
        i = at[0]
        return {key: (points[f"{key}_mean"][i], points[f"{key}_std"][i], int(points["seeds"][i]))
                for _, key, _ in REFERENCE_ROWS if f"{key}_mean" in points}
    return {}


def novib_spread(study_dir, novib, seeds):
    """The run without vibration of every seed (the path's seed-<s> for each
    study seed), as {result: (mean, std, n)} when there are at least two."""
    if not re.search(r"seed-\d+", novib):
        return {}
    summaries = []
    for seed in seeds:
        path = os.path.join(study_dir, re.sub(r"seed-\d+", f"seed-{seed}", novib, count=1), "summary.json")
        if os.path.exists(path):
            with open(path) as f:
                summaries.append(json.load(f))
    if len(summaries) < 2:
        return {}
    spread = {}
    for _, key, _ in REFERENCE_ROWS:
        values = np.array([s[key] for s in summaries if key in s], dtype=float)
        if len(values) >= 2:
            spread[key] = (values.mean(), values.std(ddof=1), len(values))
    return spread


def reference_section(study, vibrated, novib, spreads, out):
    """The reference run pair's results table and figures."""
    reference = study.get("reference", {})
    lines = ["## The reference run", ""]
    columns = []  # (header, {key: text})
    for name, role, run, spread in (("vibrated", "vibrated", vibrated, spreads[0]),
                                    ("without vibration", "novib", novib, spreads[1])):
        path = reference.get(role, "")
        if run is None:
            lines.append(f"The {name} reference run `{path}` has no results yet." if path else
                         f"No case of the reference sweep is the {name} reference run "
                         "(none has the base config's vibration).")
            continue
        status = run.summary.get("status", "completed")
        note = "" if status == "completed" else f" ({status})"
        columns.append((f"{name}: `{path}`{note}",
                        {key: significant(run.summary[key] * scale) for _, key, scale in REFERENCE_ROWS
                         if key in run.summary}))
        if spread:
            n = max(n for _, _, n in spread.values())
            columns.append((f"{name}: mean ± std over {n} seeds (same parameters)",
                            {key: mean_std(spread[key][0] * scale, spread[key][1] * scale)
                             for _, key, scale in REFERENCE_ROWS if key in spread}))
    if len(lines) > 2:
        lines.append("")
    if columns:
        rows = [[label] + [values.get(key, "") for _, values in columns] for label, key, _ in REFERENCE_ROWS]
        lines += table(["result"] + [header for header, _ in columns], rows) + [""]
    return lines + figure_links(out, out.names(), lambda name: CAPTIONS.get(name, name))


def sweep_table(sweep):
    """One row per parameter point: the varied keys, the seeds, and the results' spread."""
    points = sweep.points()
    # A test program's: each vibration's phi_B, each resumed shear's recovery strain.
    columns = list(SWEEP_COLUMNS) + [
        (label, name, scale) for name in plot_common.stage_results(sweep.cases)
        for label, scale in [plot_common.stage_result_label(name)]]
    header = ([plot.labelled(key, sweep.unit(key)) for key in sweep.keys] + ["seeds"]
              + [f"{label} mean ± std" for label, _, _ in columns])
    rows = []
    for i in range(len(points["seeds"])):
        row = [plot.value_text(points[key][i]) for key in sweep.keys] + [int(points["seeds"][i])]
        row += [mean_std(points[f"{r}_mean"][i] * s, points[f"{r}_std"][i] * s)
                if f"{r}_mean" in points else "n/a" for _, r, s in columns]
        rows.append(row)
    return table(header, rows)


def missing_text(result):
    """What is missing from a sweep, by case and seed, or why that cannot be said."""
    missing = result.missing()
    done = len(result.finished_cases())
    if missing is None:
        return f"{done} cases finished (no sweep-cases.csv, so missing cases cannot be named)."
    if not missing:
        return f"All {done} cases finished."
    names = ", ".join(f"case {row['case']}" + (f" (seed {row['seed']})" if row.get("seed") else "")
                      for row in missing)
    return f"{done} of {result.case_count()} cases finished; missing: {names}."


def sweep_section(result):
    """A sweep's table, what is missing and its figures."""
    entry = result.entry
    lines = [f"## Sweep `{entry['name']}`: {entry.get('title', '')}".rstrip(": "), ""]
    if not os.path.isdir(result.path):
        return lines + [f"Not run: `{entry['dir']}` does not exist.", ""]
    if result.sweep is None or not result.sweep.finished():
        return lines + [f"No case has finished yet. {missing_text(result)}", ""]
    sweep = result.sweep
    varied = ", ".join(f"`{key}`" for key in sweep.keys) or "nothing but the seed"
    lines += [f"Varies {varied} ({sweep.layout if len(sweep.keys) > 1 else 'one key'}); cases start from "
              f"{sweep.fork_point}. {missing_text(result)}", ""]
    lines += sweep_table(sweep) + [""]
    keys = {f"sweep_vs_{key.replace('.', '_')}": key for key in sweep.keys}

    def caption(name):
        bare = name[len(result.out.prefix):]
        if bare in keys:
            return f"{entry['name']}: Δφ, φ_A and Δε_v against {keys[bare]}"
        return f"{entry['name']}: {CAPTIONS.get(bare, bare)}"
    return lines + figure_links(result.out, result.out.names(), caption)


def collapse_section(sweeps, out):
    """Which variable collapses delta_phi of every case onto one curve
    (collapse.py): the ranking, the seeds' own scatter, the figure."""
    analysis = collapse.analyse(sweeps, out)
    if analysis is None:
        return []
    cases, ranked, floor = analysis
    names = ", ".join(f"`{n}`" for n in dict.fromkeys(cases["sweep"]))
    floor_text = "n/a" if math.isnan(floor) else f"{floor:.2f}°"
    lines = ["## What controls the weakening", "",
             f"Δφ of all {len(cases['delta_phi_deg'])} cases ({names}) against each candidate variable, "
             f"fitted by one cubic in log10 of the variable over all of them. The scatter about that "
             f"curve (RMS of the residuals) is the collapse measure; the seeds' own scatter at a "
             f"parameter point, which no variable can go below, is {floor_text}.", ""]
    rows = [[label, description, f"{rms:.2f}", f"{rms / floor:.2f}" if floor > 0 else "n/a", n]
            for _, label, description, rms, n in ranked]
    lines += table(["variable", "what", "scatter (°)", "scatter / seeds' scatter", "cases"], rows)
    lines += ["", f"Best collapse: {ranked[0][1]} ({ranked[0][2]}).", ""]
    return lines + figure_links(out, [n for n in out.names() if n == "collapse"], CAPTIONS.get)


def modulus_section(sweeps, out):
    """The modulus reduction and damping curve of each sweep of strain-controlled
    cycles over two decades (modulus.py): a row per amplitude, Darendeli's fit."""
    lines = []
    for name, sweep in sweeps:
        analysis = modulus.analyse(name, sweep, out)
        if analysis is None:
            continue
        rows, fit, small_strain = analysis
        if not lines:
            lines = ["## Modulus reduction and damping", "",
                     "Per strain amplitude, the mean over the seeds of: the secant modulus over its "
                     "seed's at the smallest amplitude (E / E_max), the damping ratio (loss factor / 2, "
                     "from the first harmonics of the periods from the third on), and the mechanical "
                     "coordination and sliding fraction at B.", ""]
        fit_text = ("no fit" if fit is None else
                    f"Darendeli's fit: ε_r = {fit[0]:.3g}, a = {fit[1]:.3g} (RMS {fit[2]:.3f})")
        lines += [f"### `{name}`: E_max = {small_strain / 1e6:.3g} MPa; {fit_text}", ""]
        lines += table(["ε_a", "E / E_max", "damping ratio", "Z_m at B", "sliding at B", "seeds"],
                       [[f"{r[0]:.3g}", f"{r[1]:.3f}", f"{r[2]:.3f}", f"{r[3]:.3f}", f"{r[4]:.3f}", r[5]]
                        for r in rows])
        lines += [""] + figure_links(out, [f"{name}_modulus_damping"], lambda n: f"{name}: modulus and damping")
    return lines


def what_was_run(study, sweeps):
    """One paragraph: the config, the seeds, the cases and the cost."""
    counts = "; ".join(f"`{r.entry['name']}` {len(r.finished_cases())} of {r.case_count()}"
                       if os.path.isdir(r.path) else f"`{r.entry['name']}` not run" for r in sweeps)
    total = sum(r.case_count() for r in sweeps)
    done = sum(len(r.finished_cases()) for r in sweeps)
    seeds = ", ".join(str(s) for s in study.get("seeds", [])) or "the config's"
    cost = ""
    if "wall_seconds" in study:
        cost = f" Wall time {duration(float(study['wall_seconds']))}"
        cost += f" with {study['jobs']} parallel jobs." if "jobs" in study else "."
    return [f"Config `{study.get('config', '?')}`, seeds {seeds}: {len(sweeps)} sweeps with {total} cases, "
            f"{done} finished ({counts}).{cost}", ""]


def build_report(study_dir):
    """Every figure into study_dir/figures and study_dir/report.md; returns the
    paths written."""
    with open(os.path.join(study_dir, "study.json")) as f:
        study = json.load(f)
    figures_dir = os.path.join(study_dir, "figures")
    reference = study.get("reference", {})
    vibrated, novib = (run_if_there(os.path.join(study_dir, reference[role])) if role in reference else None
                       for role in ("vibrated", "novib"))
    out = plot.Output(figures_dir)
    if vibrated is not None:
        plot.run_figures(vibrated, novib, out)
    elif novib is not None:
        plot.run_figures(novib, None, out)
    sweeps = [SweepResult(study_dir, entry, figures_dir) for entry in study.get("sweeps", [])]
    spreads = (reference_spread(reference.get("vibrated", ""), sweeps),
               novib_spread(study_dir, reference.get("novib", ""), study.get("seeds", [])))
    lines = [f"# {study.get('title', 'vibrotriax study')}", ""] + what_was_run(study, sweeps)
    lines += reference_section(study, vibrated, novib, spreads, out)
    for result in sweeps:
        lines += sweep_section(result)
    finished = [(r.entry["name"], r.sweep) for r in sweeps if r.sweep is not None]
    lines += modulus_section(finished, out)
    lines += collapse_section(finished, out)
    report = os.path.join(study_dir, "report.md")
    with open(report, "w") as f:
        f.write("\n".join(lines).rstrip("\n") + "\n")
    return out.written + [p for r in sweeps for p in r.out.written] + [report]


def main(argv=None):
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or args[0].startswith("-"):
        print("usage: study_report.py DIR   (DIR holds study.json)", file=sys.stderr)
        return 2
    if not os.path.exists(os.path.join(args[0], "study.json")):
        print(f"error: {args[0]} holds no study.json", file=sys.stderr)
        return 2
    for path in build_report(args[0]):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
