"""Which variable of the vibration controls the weakening: delta_phi of every
case of every sweep against each of the field's candidate variables, with a
measure of how well each collapses the cases onto one curve.

The measure: delta_phi is fitted by a cubic in log10 of the variable over
all cases at once (every sweep, every seed); its residual scatter (the RMS
of the residuals, in degrees) says how far the cases stray from one curve
of that variable. It is set against the noise floor, the scatter of
delta_phi between the seeds of one parameter point (pooled over the
points), which no variable can beat. A variable that controls the
weakening brings the residual down to that floor; one that does not leaves
the cases of different sweeps on different curves.
"""

import math

import numpy as np
from matplotlib.ticker import NullFormatter

from plot_common import plt, save, stage_results

# The candidates: (column of sweep.h5's cases, label, what it is).
VARIABLES = (
    ("velocity_scaled", "v / √(P/ρ)", "peak wall velocity over the confinement's velocity"),
    ("acceleration_scaled", "ρ d a / P", "peak wall acceleration, as a stress over P"),
    ("displacement_scaled", "u / d", "wall displacement amplitude over the grain diameter"),
    ("strain_amplitude", "ε_a", "strain amplitude of the vibrated axis"),
    ("strain_over_contact_strain", "ε_a / ε_c", "strain amplitude over the contact strain at A"),
    ("granular_temperature_B", "Θ_B", "granular temperature at B"),
    ("frequency_over_f1", "f / f_1", "frequency over the packing's first axial mode"),
    # Not a candidate of the debate, a check on the design: sweeps of
    # different durations give their cases different numbers of periods.
    ("cycles", "N", "periods of vibration the case received"),
    ("strain_travel", "ε_a N", "strain amplitude times the periods"),
)

FIT_DEGREE = 3


def pooled_cases(sweeps):
    """Every finished case of the sweeps that vibrate once from A: {column:
    array}, with `sweep` (the sweep's name) and `point` (a parameter point's
    id across sweeps, for the noise floor). A test program's sweep (stage
    results in its cases) is left out: its delta_phi is its last
    vibration's, after what its earlier stages did."""
    pooled = {}
    for name, sweep in sweeps:
        cases = sweep.cases
        if "delta_phi_deg" not in cases or len(cases["delta_phi_deg"]) == 0:
            continue
        if stage_results(cases):
            continue
        n = len(cases["delta_phi_deg"])
        columns = ["delta_phi_deg", "seed"] + [v for v, _, _ in VARIABLES]
        for column in columns:
            values = np.asarray(cases[column], dtype=float) if column in cases else np.full(n, np.nan)
            pooled.setdefault(column, []).append(values)
        pooled.setdefault("sweep", []).append(np.array([name] * n))
        # A parameter point: the values of the sweep's varied keys.
        keys = [k for k in sweep.keys if k in cases]
        pooled.setdefault("point", []).append(
            np.array([name + "".join(f"/{cases[k][i]}" for k in keys) for i in range(n)]))
    pooled = {k: np.concatenate(v) for k, v in pooled.items()}
    if pooled:  # derived, not a column of sweep.h5
        pooled["strain_travel"] = pooled["strain_amplitude"] * pooled["cycles"]
    return pooled


def noise_floor(cases):
    """The RMS deviation of delta_phi from its parameter point's mean over the
    seeds, with n - 1 per point: the seed scatter. NaN with one seed a point."""
    squares, dof = 0.0, 0
    for point in np.unique(cases["point"]):
        y = cases["delta_phi_deg"][cases["point"] == point]
        if len(y) > 1:
            squares += float(np.sum((y - y.mean()) ** 2))
            dof += len(y) - 1
    return math.sqrt(squares / dof) if dof > 0 else math.nan


def collapse_fit(x, y):
    """The cubic in log10 x through (x, y) and its residual RMS (with the fit's
    degrees of freedom); None when there are too few distinct values."""
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0)
    x, y = x[keep], y[keep]
    degree = min(FIT_DEGREE, len(np.unique(x)) - 1)
    if degree < 1 or len(x) <= degree + 1:
        return None
    coefficients = np.polyfit(np.log10(x), y, degree)
    residual = y - np.polyval(coefficients, np.log10(x))
    rms = math.sqrt(float(np.sum(residual ** 2)) / (len(x) - degree - 1))
    return coefficients, rms, len(x)


def ranking(cases):
    """[(column, label, description, rms, n)] for every variable the cases have,
    best collapse first."""
    ranked = []
    for column, label, description in VARIABLES:
        fit = collapse_fit(cases[column], cases["delta_phi_deg"])
        if fit is not None:
            ranked.append((column, label, description, fit[1], fit[2]))
    return sorted(ranked, key=lambda r: r[3])


def collapse_figure(cases, ranked, out):
    """delta_phi against each variable, one panel each, every sweep in its
    own marker, with the fit and its residual scatter."""
    if not ranked:
        return
    columns = min(3, len(ranked))
    rows = math.ceil(len(ranked) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.4 * rows), squeeze=False)
    markers = "osD^v<>"
    names = list(dict.fromkeys(cases["sweep"]))
    for ax, (column, label, _, rms, _) in zip(axes.flat, ranked):
        x, y = cases[column], cases["delta_phi_deg"]
        for k, name in enumerate(names):
            mine = (cases["sweep"] == name) & np.isfinite(x) & (x > 0)
            ax.plot(x[mine], y[mine], markers[k % len(markers)], ms=4, alpha=0.75, label=name)
        coefficients, _, _ = collapse_fit(x, y)
        finite = x[np.isfinite(x) & (x > 0)]
        grid = np.logspace(np.log10(finite.min()), np.log10(finite.max()), 100)
        ax.plot(grid, np.polyval(coefficients, np.log10(grid)), "k-", lw=1)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())  # a range under a decade labels its minor ticks
        ax.set_xlabel(label)
        ax.set_ylabel("Δφ (°)")
        ax.set_title(f"scatter {rms:.2f}°", fontsize=9)
    for ax in list(axes.flat)[len(ranked):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    save(fig, out, "collapse")


def analyse(sweeps, out):
    """The pooled cases, the ranking and the seeds' scatter of the sweeps
    [(name, Sweep)], with the figure drawn into `out`; None when no sweep has
    the field's variables (a study of an older version)."""
    cases = pooled_cases(sweeps)
    if not cases or len(cases["delta_phi_deg"]) == 0:
        return None
    ranked = ranking(cases)
    if not ranked:
        return None
    collapse_figure(cases, ranked, out)
    return cases, ranked, noise_floor(cases)
