"""Modulus reduction and damping curves of a sweep of strain-controlled
cycles: per strain amplitude, the secant modulus over its small-strain
value, the damping ratio, and the contact network, with Darendeli's
hyperbolic fit.

- E / E_max: each case's secant modulus (the settled periods' mean of the
  first harmonics' ratio) over its seed's modulus at the smallest
  amplitude, the small-strain value.
- The damping ratio is the loss factor over two, tan(delta) / 2, from the
  same first harmonics: for a loop of one harmonic it equals the loop's
  dissipated energy over 4 pi times the peak stored energy.
- Darendeli's form E / E_max = 1 / (1 + (eps / eps_r)^a), fitted by least
  squares over every case (a grid in log eps_r and a, then refined); the
  strain is the axial strain amplitude (gamma = (1 + nu) eps for a shear
  strain).
A sweep qualifies when it varies the vibration's amplitude alone over at
least two decades of strain: its smallest amplitude must be in the linear
range for E_max to be the small-strain modulus.
"""

import math

import numpy as np

from plot_common import plt, save


def qualifies(sweep):
    cases = sweep.cases
    if sweep.keys != ["vibration.amplitude"] or "dynamic_modulus" not in cases:
        return False
    strain = np.asarray(cases.get("strain_amplitude", []), dtype=float)
    strain = strain[np.isfinite(strain) & (strain > 0)]
    return len(strain) > 3 and strain.max() / strain.min() >= 100.0


def curves(sweep):
    """Per case: strain, E / E_max (by seed), damping ratio, Z_m and sliding at B."""
    c = sweep.cases
    strain = np.asarray(c["strain_amplitude"], dtype=float)
    modulus = np.asarray(c["dynamic_modulus"], dtype=float)
    seeds = np.asarray(c["seed"])
    ratio = np.full(len(strain), np.nan)
    for seed in np.unique(seeds):
        mine = seeds == seed
        smallest = np.argmin(np.where(mine, strain, np.inf))
        ratio[mine] = modulus[mine] / modulus[smallest]
    column = lambda name: np.asarray(c[name], dtype=float) if name in c else np.full(len(strain), np.nan)
    return {"strain": strain, "ratio": ratio, "damping": 0.5 * column("loss_factor"),
            "coordination": column("mechanical_coordination_number_B"),
            "sliding": column("sliding_fraction_B"), "modulus": modulus, "seed": seeds}


def hyperbolic(strain, reference, exponent):
    return 1.0 / (1.0 + (strain / reference) ** exponent)


def darendeli_fit(strain, ratio):
    """(eps_r, a, rms) of the least-squares fit; None when it cannot be made."""
    keep = np.isfinite(strain) & np.isfinite(ratio) & (strain > 0)
    x, y = strain[keep], ratio[keep]
    if len(x) < 3:
        return None

    def rms(log_r, a):
        return math.sqrt(float(np.mean((y - hyperbolic(x, 10.0 ** log_r, a)) ** 2)))

    lo, hi = math.log10(x.min()) - 1.0, math.log10(x.max()) + 1.0
    best = min((rms(lr, a), lr, a) for lr in np.linspace(lo, hi, 161) for a in np.linspace(0.3, 2.0, 69))
    _, lr0, a0 = best
    fine = min((rms(lr, a), lr, a) for lr in np.linspace(lr0 - 0.05, lr0 + 0.05, 41)
               for a in np.linspace(a0 - 0.05, a0 + 0.05, 41))
    return 10.0 ** fine[1], fine[2], fine[0]


def points(curve):
    """Per strain amplitude (mean over the seeds): strain, ratio, damping, Z_m, sliding, n."""
    strain = curve["strain"]
    rows = []
    for value in np.unique(np.round(strain, 15)):
        at = np.isclose(strain, value, rtol=1e-9)
        rows.append(tuple(float(np.nanmean(curve[k][at])) for k in
                          ("strain", "ratio", "damping", "coordination", "sliding")) + (int(at.sum()),))
    return rows


def modulus_figure(name, curve, fit, out):
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    x = curve["strain"]
    left.plot(x, curve["ratio"], "o", ms=4, label="E / E_max")
    if fit is not None:
        grid = np.logspace(np.log10(np.nanmin(x)), np.log10(np.nanmax(x)), 100)
        left.plot(grid, hyperbolic(grid, fit[0], fit[1]), "k-", lw=1,
                  label=f"1 / (1 + (ε/ε_r)^a): ε_r = {fit[0]:.2e}, a = {fit[1]:.2f}")
    left.set_xscale("log")
    left.set_xlabel("axial strain amplitude ε_a")
    left.set_ylabel("E / E_max")
    damping = left.twinx()
    damping.plot(x, curve["damping"], "s", ms=4, color="tab:red", label="damping ratio")
    damping.set_ylabel("damping ratio (loss factor / 2)", color="tab:red")
    left.legend(fontsize=7, loc="lower left")
    right.plot(x, curve["coordination"], "o", ms=4, label="Z_m at B")
    right.set_xscale("log")
    right.set_xlabel("axial strain amplitude ε_a")
    right.set_ylabel("mechanical coordination Z_m")
    sliding = right.twinx()
    sliding.plot(x, curve["sliding"], "s", ms=4, color="tab:red")
    sliding.set_ylabel("sliding fraction at B", color="tab:red")
    save(fig, out, f"{name}_modulus_damping")


def analyse(name, sweep, out):
    """(per-amplitude rows, fit) with the figure drawn; None when the sweep does not qualify."""
    if not qualifies(sweep):
        return None
    curve = curves(sweep)
    fit = darendeli_fit(curve["strain"], curve["ratio"])
    modulus_figure(name, curve, fit, out)
    return points(curve), fit, float(np.nanmean(curve["modulus"][curve["ratio"] == 1.0]))
