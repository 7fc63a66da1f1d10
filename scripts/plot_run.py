"""The figures of one run: stress-strain and dilatancy (with the run without
vibration), the vibration in time, its micromechanics, the energy ledger per
stage and the per-period dynamic response.

A figure whose data a results.h5 or summary.json does not hold (a file
written before the micromechanics, the ledger or the period table existed)
is left out without a word, so that old runs give exactly the old figures.
A `vibrotriax modes` directory also gets its ring-down.
"""

import json
import os

import numpy as np

from plot_common import Run, plt, moving_mean, save, vibration_samples


def after_compaction(run, key):
    """A series from the start of the shear: strains are measured from there."""
    return run.series[key][run.series["phase"] >= 2]


def axial_percent(run):
    return -100.0 * after_compaction(run, "eps_z")  # compression positive, as usually plotted


def vibration_label(run):
    return (f"A_v = {run.vibration('amplitude', 0):.3g} 1/s, "
            f"f_v = {run.vibration('frequency', 0):.3g} Hz")


def distinct_points_a(runs):
    """The runs with a point A of their own: cases forked at A share one, cases
    of a sweep forked earlier (another friction, pressure, ...) each have theirs."""
    distinct = []
    for run in runs:
        s = run.summary
        if not any(np.isclose(s["eps_z_A"], d.summary["eps_z_A"], rtol=1e-12, atol=0)
                   and np.isclose(s["sigma_z_A"], d.summary["sigma_z_A"], rtol=1e-12, atol=0)
                   for d in distinct):
            distinct.append(run)
    return distinct


def points_b(run):
    """(-eps_z in %, sigma_z) of each point B: a test program's vibrations at
    their window means, else the run's one B at its last strain."""
    stages = run.summary.get("stages", {})
    program = run.summary.get("program")
    if program:
        return [(-100.0 * stages[name]["eps_z_B"], stages[name]["sigma_z_B"])
                for name in program if "sigma_z_B" in stages.get(name, {})]
    return [(axial_percent(run)[-1], run.summary["sigma_z_B"])]


def recoveries(run):
    """(-eps_z in %, sigma_z at A) where each shear of a test program after a
    vibration brought sigma_z back to A's: its start's strain plus its
    recovery strain."""
    stages = run.summary.get("stages", {})
    program = run.summary.get("program") or []
    points = []
    for before, name in zip(program, program[1:]):
        recovery = stages.get(name, {}).get("recovery_strain")
        if recovery is not None:
            points.append((100.0 * (recovery - stages[before]["eps_z_end"]),
                           run.summary["sigma_z_A"]))
    return points


def stress_strain(vibrated, novib, out, labels=None):
    """q and eps_v against axial strain: with vibration, without, point A and point B.

    labels: one legend entry per vibrated run (a sweep names its varied keys);
    by default its A_v and f_v."""
    labels = labels or [vibration_label(run) for run in vibrated]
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
            ax.plot(axial_percent(run), after_compaction(run, quantity) * scale, color=color, lw=0.6,
                    label=labels[k])
        for k, run in enumerate(distinct_points_a(vibrated if vibrated else [novib])):
            summary = run.summary
            y = ((summary["sigma_z_A"] - run.pressure) * scale if quantity == "q"
                 else 100.0 * summary["eps_v_A"])
            ax.plot(-100.0 * summary["eps_z_A"], y, "o", ms=8, mfc="none", mec="k", mew=1.5,
                    label="point A" if k == 0 else None, zorder=5)
        if quantity == "q":
            drawn = 0
            for run in vibrated:
                for eps_z_percent, sigma_z in points_b(run):
                    ax.plot(eps_z_percent, (sigma_z - run.pressure) * scale,
                            "s", ms=7, mfc="none", mec="k", mew=1.2, zorder=5,
                            label="point B (windowed mean)" if drawn == 0 else None)
                    drawn += 1
            drawn = 0
            for run in vibrated:
                for eps_z_percent, sigma_z in recoveries(run):
                    ax.plot(eps_z_percent, (sigma_z - run.pressure) * scale, "^", ms=7,
                            mfc="none", mec="k", mew=1.2, zorder=5,
                            label="σz back at A's (recovery strain)" if drawn == 0 else None)
                    drawn += 1
        ax.set_xlabel("axial strain −εz (%)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        save(fig, out, name)


def vibration_time(run, out):
    """sigma_z and eps_v during the vibration, with the moving-window mean of point B."""
    samples = vibration_samples(run)
    if samples is None:
        return
    during, t = samples
    s = run.series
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
    top.set_title(vibration_label(run))
    bottom.set_xlabel("time since the start of vibration (s)")
    save(fig, out, "vibration_time")


NETWORKS = (("", "all contacts", "k"), ("_strong", "strong network", "tab:red"),
            ("_weak", "weak network", "tab:blue"))

# (y label, series name, networks drawn); a panel is drawn when its first
# network's series exists.
MICROMECHANICS_PANELS = (
    ("fabric anisotropy a_c (1)", "fabric_anisotropy", NETWORKS),
    ("force-fabric anisotropy (1)", "force_fabric_anisotropy", NETWORKS),
    ("sliding fraction (1)", "sliding_fraction", NETWORKS[:2]),
    # The field's variables (runs since they were recorded).
    ("granular temperature (1)", "granular_temperature",
     (("", "Θ = ρ <|v - v_affine|²> / P", "tab:purple"),)),
    ("contact strain (1)", "contact_strain", (("", "mean overlap / (r_a + r_b)", "tab:brown"),)),
)


def micromechanics_time(run, out):
    """What the contact network does while the stress drops: sigma_z above the
    fabric and force-fabric anisotropy, the sliding contacts, the granular
    temperature and the contact strain (when the run has them) and the
    mechanical coordination (with the rattlers), all against time in the
    vibration."""
    samples = vibration_samples(run)
    s = run.series
    panels = [p for p in MICROMECHANICS_PANELS if p[1] in s]
    coordination = "mechanical_coordination_number" in s
    if samples is None or not (panels or coordination):
        return
    during, t = samples
    rows = 1 + len(panels) + coordination
    fig, axes = plt.subplots(rows, 1, figsize=(7, 1.9 * rows + 0.8), sharex=True)
    axes[0].plot(t, s["sigma_z"][during] * 1e-3, color="tab:blue", lw=0.6)
    axes[0].set_ylabel("σz (kPa)")
    axes[0].set_title(f"micromechanics during the vibration ({vibration_label(run)})")
    for ax, (ylabel, name, networks) in zip(axes[1:], panels):
        for suffix, label, color in networks:
            if name + suffix in s:
                ax.plot(t, s[name + suffix][during], color=color, lw=0.7, label=label)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7, loc="best", ncol=len(networks))
    if coordination:
        coordination_panel(axes[-1], t, during, s)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time since the start of vibration (s)")
    save(fig, out, "micromechanics_time")


def coordination_panel(ax, t, during, s):
    """Z_m beside the plain Z (which counts rattlers), and the rattler fraction
    on its own scale: a falling Z_m with rising rattlers is the network opening."""
    ax.plot(t, s["mechanical_coordination_number"][during], color="k", lw=0.8,
            label="mechanical Z_m (rattlers excluded)")
    ax.plot(t, s["coordination_number"][during], color="0.55", lw=0.6, label="Z = 2C/N")
    ax.set_ylabel("coordination (1)")
    handles, labels = ax.get_legend_handles_labels()
    if "rattler_fraction" in s:
        twin = ax.twinx()
        twin.plot(t, s["rattler_fraction"][during], color="tab:orange", lw=0.7, label="rattler fraction")
        twin.set_ylabel("rattler fraction (1)", color="tab:orange")
        twin.tick_params(axis="y", colors="tab:orange")
        more_handles, more_labels = twin.get_legend_handles_labels()
        handles, labels = handles + more_handles, labels + more_labels
    ax.legend(handles, labels, fontsize=7, loc="best", ncol=3)


# The sinks of the boundary work, in the order they are stacked.
ENERGY_SINKS = (("energy_kinetic", "ΔE_kin", "tab:orange"), ("energy_elastic", "ΔE_el", "tab:green"),
                ("dissipated_viscous", "D_visc", "tab:blue"), ("dissipated_friction", "D_fric", "tab:red"),
                ("dissipated_damping", "D_damp", "tab:purple"))


def closure_error(ledger):
    """(W - sum of the sinks) / W of one stage; NaN when no work was done."""
    work = ledger["work_boundary"]
    rest = sum(ledger.get(key, 0.0) for key, _, _ in ENERGY_SINKS)
    return (work - rest) / work if work != 0 else float("nan")


def energy_scale(values):
    """A unit that keeps the bar heights between 0.1 and 1000."""
    top = max((abs(v) for v in values), default=0.0)
    for factor, unit in ((1.0, "J"), (1e3, "mJ"), (1e6, "µJ"), (1e9, "nJ")):
        if top * factor >= 0.1:
            return factor, unit
    return 1e9, "nJ"


def energy_stages(run, out):
    """Per stage, the boundary work beside the stack of where it went (gains
    and losses stacked up, releases such as a drop of elastic energy down),
    with the net of the stack marked: it meets W when the ledger closes.

    One panel per stage with its own energy scale: the compaction's work can be
    orders of magnitude above the vibration's, and on a common axis the
    small stages would vanish."""
    ledgers = run.summary.get("energy")
    if not ledgers:
        return
    stages = [name for name in run.summary.get("stages", {}) if name in ledgers]
    stages += [name for name in ledgers if name not in stages]
    fig, axes = plt.subplots(1, len(stages) + 1, figsize=(2.6 * len(stages) + 1.8, 4.8),
                             gridspec_kw={"width_ratios": [1.0] * len(stages) + [0.7]})
    for ax, name in zip(axes, stages):
        stage_bars(ax, name, ledgers[name])
    axes[-1].axis("off")  # the legend's column, so that it covers no bar
    axes[-1].legend(*axes[0].get_legend_handles_labels(), loc="center left", fontsize=8)
    worst = run.summary.get("energy_closure_error_max")
    if worst is not None:
        fig.suptitle(f"energy ledger per stage; largest closure error in the run {100.0 * worst:.2g} %",
                     fontsize=10)
    save(fig, out, "energy_stages")


def stage_bars(ax, name, ledger):
    """One stage's W bar and its stacked sinks, in a unit that suits the stage."""
    factor, unit = energy_scale([ledger["work_boundary"]] + [ledger.get(k, 0.0) for k, _, _ in ENERGY_SINKS])
    ax.bar(0, ledger["work_boundary"] * factor, width=0.6, color="0.3", label="boundary work W")
    up = down = 0.0
    for key, label, color in ENERGY_SINKS:
        value = ledger.get(key, 0.0) * factor
        ax.bar(1, value, width=0.6, bottom=up if value >= 0 else down, color=color, label=label)
        up, down = (up + value, down) if value >= 0 else (up, down + value)
    ax.hlines(up + down, 0.6, 1.4, color="k", lw=2.0, label="net sum of the sinks")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks([0, 1], ["W", "sinks"])
    ax.set_xlim(-0.6, 1.6)
    ax.set_ylabel(f"energy ({unit})")
    error = closure_error(ledger)
    closure = "n/a (W = 0)" if np.isnan(error) else f"{100.0 * error:.2g} %"
    ax.set_title(f"{name}\nclosure error {closure}", fontsize=9)
    ax.grid(alpha=0.3, axis="y")


def dynamic_response(run, out):
    """The stroboscopic view, one point per vibration period: dynamic modulus,
    loss factor and the period's mean axial stress (a sudden drop first, then
    a tendency to stabilise)."""
    p = run.periods
    if p is None or len(p.get("period", [])) == 0:
        return
    n = p["period"]
    fig, (modulus, loss, stress) = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    modulus.plot(n, p["dynamic_modulus"] * 1e-6, "o-", ms=3, color="tab:blue")
    modulus.set_ylabel("dynamic modulus (MPa)")
    modulus.set_title(f"per-period response ({vibration_label(run)})")
    loss.plot(n, p["loss_factor"], "o-", ms=3, color="tab:red")
    loss.set_ylabel("loss factor tan δ (1)")
    mean = p["sigma_z_mean"] * 1e-3
    if "sigma_z_amplitude" in p:
        amplitude = p["sigma_z_amplitude"] * 1e-3
        stress.fill_between(n, mean - amplitude, mean + amplitude, color="tab:blue", alpha=0.2,
                            label="± first-harmonic amplitude")
    stress.plot(n, mean, "o-", ms=3, color="k", label="mean σz over the period")
    stress.axhline(run.summary["sigma_z_A"] * 1e-3, color="0.4", ls="--", lw=1, label="σz at point A")
    stress.set_ylabel("σz (kPa)")
    stress.legend(fontsize=8, loc="best")
    stress.set_xlabel("vibration period (0 = the first)")
    for ax in (modulus, loss, stress):
        ax.grid(alpha=0.3)
    save(fig, out, "dynamic_response")


def vibrated_run_figures(run, out):
    """The figures of one vibrated run that need no other run."""
    vibration_time(run, out)
    micromechanics_time(run, out)
    energy_stages(run, out)
    dynamic_response(run, out)


def ring_down(run, out):
    """A `vibrotriax modes` directory: the pulsed run's stress on the vibrated
    pair less its unpulsed twin's (at-rest/), against the time since the state,
    with the envelope exp(-zeta 2 pi f_1 t) of the mode measured."""
    modes_path = os.path.join(run.path, "modes.json")
    twin_path = os.path.join(run.path, "at-rest")
    if not (os.path.exists(modes_path) and os.path.exists(os.path.join(twin_path, "results.h5"))):
        return
    with open(modes_path) as f:
        modes = json.load(f)
    column = "sigma_" + modes.get("axis", "z")
    twin = Run(twin_path)
    s, r = run.series, twin.series
    n = min(len(s["t"]), len(r["t"]))
    start = s["t"][:n][s["phase"][:n] == 2][-1]
    during = (s["phase"][:n] == 3)
    t = s["t"][:n][during] - start
    response = (s[column][:n] - r[column][:n])[during]
    fig, ax = plt.subplots(figsize=(7, 3.4))
    ax.plot(t * 1e3, response * 1e-3, color="tab:blue", lw=0.8, label=f"{column}, pulsed − at rest")
    f1, zeta = modes.get("first_mode_hz"), modes.get("damping_ratio")
    if f1 and zeta:
        after = t >= 1.5 / modes["pulse_frequency_hz"]
        peak = np.max(np.abs(response[after])) if after.any() else 0.0
        t0 = t[after][0] if after.any() else 0.0
        envelope = peak * np.exp(-zeta * 2 * np.pi * f1 * (t[after] - t0))
        for sign in (1, -1):
            ax.plot(t[after] * 1e3, sign * envelope * 1e-3, "k--", lw=0.7,
                    label="exp(−ζ 2π f₁ t)" if sign == 1 else None)
        title = f"ring-down at {modes['state']}: f₁ = {f1:.0f} Hz, ζ = {zeta:.3f}"
    else:
        title = f"ring-down at {modes['state']}: no mode (the response does not ring)"
    ax.set_xlabel("time since the state (ms)")
    ax.set_ylabel("stress response (kPa)")
    ax.set_xlim(0, min(t[-1], 10.0 / f1 if f1 else t[-1]) * 1e3)
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    save(fig, out, "ring_down")


def run_figures(run, novib, out):
    """Every figure of a run directory (and of a study's reference run)."""
    ring_down(run, out)
    if run.vibrated:
        stress_strain([run], novib, out)
        vibrated_run_figures(run, out)
    else:  # a run without vibration alone
        stress_strain([], run, out)
        energy_stages(run, out)
