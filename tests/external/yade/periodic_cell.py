# A periodic cell in Yade (Debian 12's yade 2023.02a), logged so that
# vibrotriax's periodic cell can be compared with it: Yade's
# PeriTriaxController compacting a cloud isotropically to a pressure P in a
# periodic, axis-aligned cell (no walls).
#
#   yade -n -x tests/external/yade/periodic_cell.py --out DIR [options]
#
# (-n: no GUI, -x: exit when the script ends; --help lists the options.)
# Every option can also come from the environment as VT_YADE_<OPTION>, e.g.
# VT_YADE_STEPS=5000 (upper case, '-' as '_'); the command line wins.
#
# Writes into DIR:
#   packing.csv   the initial cloud, "x,y,z,r" rows (header line first), in
#                 the coordinates of a vibrotriax cell [0, size]^3 (the
#                 periodic cell is [0, Lx] x [0, Ly] x [0, Lz], origin 0).
#   series.csv    one row every `interval` steps (and step 0), see COLUMNS.
#   params.json   every setting, dt, the controller's and the cell's
#                 attributes, the contact constants, and when the mean stress
#                 reached P within 1 % (checked on every step).
#
# The set-up follows triaxial_cell.py: FrictViscoMat spheres (E = 1e8,
# poisson = kt/kn = 0.3, betan = 0.3, no friction, density 1000), no local
# damping, dt = 0.5 PWaveTimeStep(), a makeCloud cloud (periodic=True: no
# overlap across the faces either) or --packing. O.periodic = True and
# O.cell.hSize = diag(Lx, Ly, Lz).
#
# What Yade does (read in Yade's sources, pkg/dem/PeriIsoCompressor.cpp,
# NewtonIntegrator.cpp, core/Cell.cpp, Shop::getStress; checked by running):
#
# * Cell. At the start of every step (before the engines) Yade integrates
#   hSize += dt velGrad hSize (and trsf likewise) with the velGrad set in the
#   previous step (checked to the bit: after n steps at velGrad = -2 from
#   step 1 on, L = L0 (1 - 2 dt)^(n-1)). Particle positions are never rescaled and never wrapped
#   (Cell.homoDeform = 2, the default): NewtonIntegrator moves the spheres
#   with the cell through their velocities, vel += (velGrad - prevVelGrad)
#   pos (the jump of the mean field when velGrad changes, pos unwrapped),
#   plus the convective term dt prevVelGrad vel, then pos += dt vel.
#   state.vel is thus the absolute velocity, mean field velGrad pos included;
#   the kinetic energy logged here is of the fluctuation vel - velGrad pos.
#   The contact geometry sees the image's velocity through velGrad hSize
#   cellDist (Ig2 periodic shift).
# * Stress. PeriTriaxController (dynCell = False) computes, every globUpdate
#   steps (Yade's default 5, here 1) and every step while stiff has a zero
#   component (no contacts), stressTensor = (1/V) sum_contacts f (x) branch with
#   f = -(normalForce + shearForce) (force on id1), branch = x2 + hSize
#   cellDist - x1, V = det hSize: the Love-Weber contact stress, tension
#   positive, NO kinetic (Reynolds) term. utils.getStress() is the same sum
#   (same sign), computed here after the step, with the positions Newton
#   just moved. stiff[i] = mean over real contacts of |n_i| kn + (1-|n_i|) ks.
#   Between updates the controller predicts its stress[i] +=
#   velGrad_ii dt / L_i * stiff_i / A_i (A_i = the face area L_j L_k).
# * Gain, per stress-controlled axis i (stressMask = 7: all):
#     e = (goal_i - stress_i) A_i / stiff_i / dt   (dimensionally m/s, not
#                                                   1/s: Yade's own FIXME)
#     e = (1 - growDamping) e + 0.8 prevGrow_i     (Yade: 0.25, here 0.9)
#     e = clamp(e, -maxStrainRate_i, maxStrainRate_i)
#     e = max(e, -(L_i - 2.1 maxBodySpan_i) / dt)
#     velGrad_ii = e;  prevGrow_i = e
#   With no contacts stiff = 0 and the divisor is 1: the cell closes at
#   maxStrainRate until the spheres jam. The filter's static gain is
#   (1 - growDamping) / (1 - 0.8): 3.75 with Yade's 0.25 (as
#   TriaxialStressController's walls), 0.5 with 0.9. With Yade's 0.25 the
#   jammed cell chatters at +-maxStrainRate with period 2 (the dashpots
#   answer the velocity jump dVelGrad pos at once; the loop gain grows as
#   A / stiff ~ L^2): the stress swings +-12 % and its mean can stay off P
#   by 5 % (1000 spheres: 37.8 kPa), since a symmetric +-max cycle holds
#   whatever the error. growDamping = 0.6 is stable for 200 spheres, not
#   for 1000; 0.9 is for both.
#   The controller writes cell.velGrad directly (not nextVelGrad), so
#   NewtonIntegrator of the same step already uses it.
# * relStressTol (3e-5), absStressTol (1e3 Pa) and maxUnbalanced only decide
#   when doneHook runs; with doneHook empty nothing happens (the simulation
#   is never paused), so they do not change the run. maxUnbalanced is set to
#   0 here (never reached). mass only matters with dynCell = True.
#
# Pitfalls: positions are not wrapped (packing.csv holds the initial ones,
# inside the box); a --packing cloud made for walls may overlap across the
# periodic faces (params.json: initial_overlaps counts them); with
# --perturb-ulp and a makeCloud cloud (no contacts) the perturbation waits
# for the first step that ends with a real contact (a 1-ulp shift of a free
# sphere at step 0 left the whole run bit-identical: absorbed by rounding
# before the sphere touched another); every axis is controlled on its own,
# so the cell does not stay cubic (L_i differ by up to 3 %).
#
# What to expect (defaults: 200 spheres of 1 cm, seed 1, 0.17 m, porosity
# 0.83; 2 /s): the cell closes at the rate limit until ~12000 steps, the
# mean stress first reaches 40 kPa +-1 % at step 13591 and stays there from
# step 16028; at 20000 steps porosity 0.3659, coordination 6.23, unbalanced
# force 0.017; ~3 s. 1000 spheres (--n 1000 --size 0: 0.282 m): within 1 %
# from step 13013, at 20000 steps porosity 0.3630, coordination 5.92 (still
# settling: static at 40000 steps, porosity 0.3622, coordination 6.30);
# ~11 s for 20000 steps. Yade is bit-reproducible from run to run; +-1 ulp
# moves the final porosity by ~1e-3 and the coordination by ~0.05.

import argparse
import json
import math
import os
import sys
import time

import numpy as np
from yade import pack, utils
import yade

COLUMNS = [
    ("step", "steps done (O.iter after the step)"),
    ("t", "s, simulated time"),
    ("length_x", "m, cell length O.cell.hSize[0,0] (the one the step used)"),
    ("length_y", "m"),
    ("length_z", "m"),
    ("velgrad_x", "1/s, O.cell.velGrad[0,0] set by the controller this step (tension positive)"),
    ("velgrad_y", "1/s"),
    ("velgrad_z", "1/s"),
    ("stress_xx", "Pa, utils.getStress()[0,0] after the step, Yade's sign: tension positive"),
    ("stress_yy", "Pa"),
    ("stress_zz", "Pa"),
    ("sigma_x", "Pa, -stress_xx: compression positive"),
    ("sigma_y", "Pa"),
    ("sigma_z", "Pa"),
    ("mean_stress", "Pa, -trace(utils.getStress())/3: compression positive"),
    ("mean_stress_avg", "Pa, mean_stress averaged over the steps since the previous row (this "
     "one included): the period-2 chatter averaged out"),
    ("ctrl_sigma_x", "Pa, -PeriTriaxController.stress[0] (its own, predicted between updates)"),
    ("ctrl_sigma_y", "Pa"),
    ("ctrl_sigma_z", "Pa"),
    ("porosity", "1, 1 - sum of sphere volumes / O.cell.volume"),
    ("coordination", "1, 2 contacts_pair / number of spheres"),
    ("contacts_pair", "real sphere-sphere interactions"),
    ("kinetic_energy", "J, translational (of vel - velGrad pos) + rotational, spheres"),
    ("unbalanced_force", "1, utils.unbalancedForce() (NaN without contacts)"),
]

OPTIONS = [
    # name, type, default, help
    ("out", str, "yade-periodic", "output directory (created)"),
    ("n", int, 200, "number of spheres"),
    ("seed", int, 1, "seed of makeCloud"),
    ("steps", int, 20000, "steps to run"),
    ("interval", int, 100, "steps between logged rows"),
    ("size", float, 0.17, "m, side of the cube [0, size]^3; 0: vibrotriax's cell.size = auto "
     "(the solid fraction of 1200 spheres of 1 cm in 0.3 m, of --n spheres or of --packing)"),
    ("radius", float, 0.01, "m, sphere radius (all equal)"),
    ("young", float, 1e8, "Pa, E of the spheres"),
    ("poisson", float, 0.3, "Yade's poisson: kt/kn (E_T/E_N)"),
    ("betan", float, 0.3, "normal damping ratio of the spheres"),
    ("density", float, 1000.0, "kg/m^3"),
    ("pressure", float, 40e3, "Pa, target stress on every axis (compression)"),
    # 2 / s: the jammed state is reached in ~10^4 steps from the reference
    # cloud (solid fraction 0.17-0.19); the strain per step is then 3e-5, the
    # inertial number I = rate 2r sqrt(rho/P) = 6e-3 (quasi-static enough
    # for a compaction), the cell faces move at rate L ~ 0.3-0.6 m/s, below
    # the wall cell's max_vel = 1 m/s.
    ("max_strain_rate", float, 2.0, "1/s, PeriTriaxController.maxStrainRate on every axis"),
    # 0.9, not Yade's 0.25: with 0.25 the cell chatters at +-maxStrainRate
    # with period 2 once jammed (the dashpots answer the velocity jump
    # dVelGrad pos at once) and the stress swings +-12 % about a mean that
    # can stay 5 % off P (1000 spheres). The loop gain grows as L^2 (e has
    # A / stiff in it): 0.6 is enough for 200 spheres, not for 1000.
    ("grow_damping", float, 0.9, "PeriTriaxController.growDamping (Yade's default 0.25)"),
    # 1, not Yade's 5: the controller then acts on the stress of the current
    # step, never on its own prediction (as triaxial_cell.py's intervals).
    ("glob_update", int, 1, "PeriTriaxController.globUpdate (steps between stress/stiffness "
     "updates; Yade's default 5)"),
    ("damping", float, 0.0, "NewtonIntegrator.damping (Cundall local damping)"),
    ("homo_deform", int, 2, "Cell.homoDeform (Yade's default 2)"),
    ("verlet_dist", float, -0.5,
     "InsertionSortCollider.verletDist (negative: times the smallest radius)"),
    ("dt_fraction", float, 0.5, "dt = fraction * PWaveTimeStep()"),
    ("packing", str, "", "x,y,z,r CSV to start from instead of makeCloud"),
    ("box", str, "", "the cell: Lx,Ly,Lz, or x0,x1,y0,y1,z0,z1 as for triaxial_cell.py "
     "(L = x1 - x0; default: [0, size]^3)"),
    ("friction", float, 0.0, "tan of the spheres' friction angle"),
    ("perturb_ulp", int, 0, "move the first sphere that touches another along x by this many "
     "ulps (at step 0, or after the first step that ends with a real contact)"),
]


def parse_arguments(argv):
    parser = argparse.ArgumentParser(
        prog="yade -n -x periodic_cell.py",
        description="A periodic cell in Yade (PeriTriaxController), logged for comparison "
                    "with vibrotriax.")
    for name, kind, default, text in OPTIONS:
        env = os.environ.get("VT_YADE_" + name.upper())
        value = kind(env) if env is not None else default
        parser.add_argument("--" + name.replace("_", "-"), dest=name, type=kind, default=value,
                            help="%s (default %s)" % (text, value))
    return parser.parse_args(argv)


def real_interactions():
    return [i for i in O.interactions if i.isReal]


def cell_lengths(a, solid_volume):
    if a.box:
        v = [float(x) for x in a.box.split(",")]
        if len(v) == 3:
            return v
        if len(v) == 6:
            return [v[1] - v[0], v[3] - v[2], v[5] - v[4]]
        raise ValueError("--box takes Lx,Ly,Lz or x0,x1,y0,y1,z0,z1")
    size = a.size
    if size <= 0:
        reference = 1200.0 * (4.0 / 3.0 * math.pi * 0.01 ** 3) / 0.3 ** 3
        size = (solid_volume / reference) ** (1.0 / 3.0)
    return [size, size, size]


def periodic_overlaps(lengths):
    """Pairs (i, j, overlap) of overlapping spheres, nearest images."""
    pos = np.array([list(b.state.pos) for b in O.bodies])
    rad = np.array([b.shape.radius for b in O.bodies])
    box = np.array(lengths)
    found = []
    for i in range(len(pos) - 1):
        d = pos[i + 1:] - pos[i]
        d -= box * np.round(d / box)
        dist = np.sqrt((d * d).sum(axis=1))
        gap = dist - (rad[i + 1:] + rad[i])
        for k in np.nonzero(gap < 0.0)[0]:
            found.append((i, i + 1 + int(k), float(-gap[k])))
    return found


def build(a):
    """The scene; returns the cell lengths, the initial overlaps, the perturbed id."""
    O.reset()
    spheres = []
    if a.packing:
        with open(a.packing) as f:
            next(f)
            spheres = [tuple(float(v) for v in line.split(",")) for line in f if line.strip()]
        solid = sum(4.0 / 3.0 * math.pi * r ** 3 for _, _, _, r in spheres)
    else:
        solid = a.n * 4.0 / 3.0 * math.pi * a.radius ** 3
    lengths = cell_lengths(a, solid)
    O.periodic = True
    O.cell.hSize = Matrix3(lengths[0], 0, 0, 0, lengths[1], 0, 0, 0, lengths[2])
    O.cell.homoDeform = a.homo_deform
    mat = O.materials.append(FrictViscoMat(
        young=a.young, poisson=a.poisson, density=a.density,
        frictionAngle=math.atan(a.friction), betan=a.betan, label="spheres"))
    if a.packing:
        for x, y, z, r in spheres:
            O.bodies.append(utils.sphere((x, y, z), r, material=mat))
    else:
        cloud = pack.SpherePack()
        made = cloud.makeCloud(Vector3(0, 0, 0), Vector3(*lengths), rMean=a.radius, rRelFuzz=0.0,
                               num=a.n, periodic=True, seed=a.seed)
        if made != a.n:
            raise RuntimeError("makeCloud placed %d of %d spheres: lower --n or raise --size"
                               % (made, a.n))
        # Not toSimulation(): it would set the cell from the pack's own.
        for c, r in cloud:
            O.bodies.append(utils.sphere(c, r, material=mat))
    overlaps = periodic_overlaps(lengths)
    perturbed = None
    if a.perturb_ulp and overlaps:
        # The first sphere touching another: a rattler at rest would carry
        # the change nowhere. A cloud has none: main() waits for a contact.
        perturbed = min(i for i, _, _ in overlaps)
        perturb(perturbed, a.perturb_ulp)

    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=a.verlet_dist),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom()],
            [Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys()],
            [Law2_ScGeom_FrictViscoPhys_CundallStrackVisco()]),
        PeriTriaxController(
            label="peri", dynCell=False, stressMask=7,
            goal=Vector3(-a.pressure, -a.pressure, -a.pressure),
            maxStrainRate=Vector3(a.max_strain_rate, a.max_strain_rate, a.max_strain_rate),
            growDamping=a.grow_damping, globUpdate=a.glob_update,
            maxUnbalanced=0.0, doneHook=""),
        NewtonIntegrator(damping=a.damping, gravity=(0, 0, 0)),
    ]
    O.dt = a.dt_fraction * utils.PWaveTimeStep()
    return lengths, overlaps, perturbed


def perturb(body_id, ulps):
    state = O.bodies[body_id].state
    x = state.pos[0]
    for _ in range(abs(ulps)):
        x = math.nextafter(x, math.inf if ulps > 0 else -math.inf)
    state.pos = Vector3(x, state.pos[1], state.pos[2])


def write_packing(path):
    with open(path, "w") as f:
        f.write("x,y,z,r\n")
        for b in O.bodies:
            p = b.state.pos
            f.write("%.17g,%.17g,%.17g,%.17g\n" % (p[0], p[1], p[2], b.shape.radius))


def row(peri, solid_volume, mean_avg):
    hsize, velgrad = O.cell.hSize, O.cell.velGrad
    stress = utils.getStress()
    pairs = len(real_interactions())
    kinetic = 0.0
    for b in O.bodies:
        s = b.state
        fluct = s.vel - velgrad * s.pos
        kinetic += 0.5 * s.mass * fluct.squaredNorm() + 0.5 * s.angVel.dot(
            Vector3(s.inertia[0] * s.angVel[0], s.inertia[1] * s.angVel[1],
                    s.inertia[2] * s.angVel[2]))
    unbalanced = utils.unbalancedForce() if pairs > 0 else float("nan")
    n = len(O.bodies)
    return ([O.iter, O.time] + [hsize[k, k] for k in range(3)] +
            [velgrad[k, k] for k in range(3)] + [stress[k, k] for k in range(3)] +
            # + 0.0: no "-0" in the file.
            [-stress[k, k] + 0.0 for k in range(3)] +
            [-stress.trace() / 3.0 + 0.0, mean_avg + 0.0] +
            [-peri.stress[k] + 0.0 for k in range(3)] +
            [1.0 - solid_volume / O.cell.volume, 2.0 * pairs / n, pairs, kinetic, unbalanced])


def contact_constants():
    """kn, ks, cn of the real interactions, as the installed Yade computed them."""
    found = set()
    for i in real_interactions():
        found.add((i.phys.kn, i.phys.ks, i.phys.cn))
    return [{"kn": kn, "ks": ks, "cn": cn} for kn, ks, cn in sorted(found)]


def main(argv):
    a = parse_arguments(argv)
    os.makedirs(a.out, exist_ok=True)
    started = time.time()
    lengths, overlaps, perturbed = build(a)
    peri = [e for e in O.engines if isinstance(e, PeriTriaxController)][0]
    write_packing(os.path.join(a.out, "packing.csv"))
    solid_volume = sum(4.0 / 3.0 * math.pi * b.shape.radius ** 3 for b in O.bodies)
    initial_porosity = 1.0 - solid_volume / O.cell.volume
    constants = []
    # When the stress reached P within 1 %, checked on every step: the first
    # step, and the first step after which it stayed there (to the end), for
    # the mean stress, for its mean over the last two steps (the controller
    # chatters with period 2) and for every axis' two-step mean.
    reach = {k: [None, None] for k in ("mean", "mean_2step", "axes_2step")}
    previous = None
    perturbed_step = 0 if perturbed is not None else None
    with open(os.path.join(a.out, "series.csv"), "w") as f:
        f.write(",".join(name for name, _ in COLUMNS) + "\n")
        first = row(peri, solid_volume, 0.0)
        f.write(",".join("%.17g" % v for v in first) + "\n")
        while O.iter < a.steps:
            total, count = 0.0, 0
            # O.step() runs one iteration synchronously; O.run(n, True)
            # costs ~40 ms of polling per call.
            for _ in range(min(a.interval, a.steps - O.iter)):
                O.step()
                if a.perturb_ulp and perturbed is None:
                    touching = [min(i.id1, i.id2) for i in real_interactions()]
                    if touching:
                        perturbed, perturbed_step = min(touching), O.iter
                        perturb(perturbed, a.perturb_ulp)
                s = utils.getStress()
                sigma = [-s[k, k] for k in range(3)]
                mean = sum(sigma) / 3.0
                total += mean
                count += 1
                two = [0.5 * (x + y) for x, y in zip(sigma, previous)] if previous else None
                previous = sigma
                errors = {"mean": abs(mean - a.pressure) / a.pressure}
                if two:
                    errors["mean_2step"] = abs(sum(two) / 3.0 - a.pressure) / a.pressure
                    errors["axes_2step"] = max(abs(x - a.pressure) for x in two) / a.pressure
                for key in reach:
                    if errors.get(key, math.inf) <= 0.01:
                        if reach[key][0] is None:
                            reach[key][0] = O.iter
                        if reach[key][1] is None:
                            reach[key][1] = O.iter
                    else:
                        reach[key][1] = None
            f.write(",".join("%.17g" % v for v in row(peri, solid_volume, total / count)) + "\n")
            if not constants:
                constants = contact_constants()
    elapsed = time.time() - started
    mass = a.density * 4.0 / 3.0 * math.pi * a.radius ** 3
    params = {
        "yade_version": yade.config.version,
        "options": vars(a),
        "dt": O.dt,
        "pwave_time_step": utils.PWaveTimeStep(),
        "sphere_mass": O.bodies[0].state.mass,
        "spheres": len(O.bodies),
        "friction": math.tan(math.atan(a.friction)),
        "cell_lengths_initial": lengths,
        "cell_lengths_final": [O.cell.hSize[k, k] for k in range(3)],
        "initial_porosity": initial_porosity,
        "initial_overlaps": len(overlaps),
        "initial_max_overlap": max([o for _, _, o in overlaps], default=0.0),
        "perturbed_id": perturbed,
        "perturbed_after_step": perturbed_step,
        "expected": {
            "kn": a.young * a.radius,
            "ks": a.poisson * a.young * a.radius,
            "cn_pair": 2.0 * a.betan * math.sqrt(0.5 * mass * a.young * a.radius),
        },
        "measured_contact_constants": constants,
        "engines": [type(e).__name__ for e in O.engines],
        "peri": {k: v for k, v in peri.dict().items()
                 if k in ("dynCell", "stressMask", "maxStrainRate", "maxUnbalanced",
                          "absStressTol", "relStressTol", "growDamping", "globUpdate",
                          "doneHook", "maxBodySpan", "mass", "goal")},
        "cell": {"homoDeform": O.cell.homoDeform, "flipFlippable": O.cell.flipFlippable},
        "newton_damping": O.engines[-1].damping,
        "collider_verletDist": O.engines[1].verletDist,
        "collider_numReinit": O.engines[1].numReinit,
        "collider_numAction": O.engines[1].numAction,
        # Steps (checked on every step) at which |mean_stress - P| <= 1 % P
        # ("mean"), the same for the mean of the last two steps
        # ("mean_2step"), and max over the axes of the two-step mean
        # |sigma_i - P| <= 1 % P ("axes_2step"): first, and settled (from
        # then on to the end; null if it was outside the band at the end).
        "first_within_1pct": {k: v[0] for k, v in reach.items()},
        "settled_within_1pct": {k: v[1] for k, v in reach.items()},
        "columns": dict(COLUMNS),
        "steps_done": O.iter,
        "wall_seconds": elapsed,
    }
    for k in ("maxStrainRate", "maxBodySpan", "goal"):
        params["peri"][k] = list(params["peri"][k])
    if math.isnan(params["peri"]["mass"]):
        params["peri"]["mass"] = None  # NaN (Yade's default): JSON has no NaN
    with open(os.path.join(a.out, "params.json"), "w") as f:
        json.dump(params, f, indent=1, sort_keys=True)
    print("periodic_cell: %d spheres, %d steps, dt = %.6g s, %.1f s wall; wrote %s"
          % (len(O.bodies), O.iter, O.dt, elapsed, a.out))


main(sys.argv[1:])
