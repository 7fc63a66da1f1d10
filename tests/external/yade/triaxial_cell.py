# A triaxial cell in Yade (Debian 12's yade 2023.02a), logged so that
# vibrotriax can be compared with it step for step: the first steps of an
# isotropic compaction of a makeCloud packing, or (--packing, --box,
# --strain-rate) a frictional shear at a constant axial strain rate from a
# given packing at rest, the lateral walls holding the pressure.
#
#   yade -n -x tests/external/yade/triaxial_cell.py --out DIR [options]
#
# (-n: no GUI, -x: exit when the script ends; --help lists the options.)
# Every option can also come from the environment as VT_YADE_<OPTION>, e.g.
# VT_YADE_STEPS=5000 (upper case, '-' as '_'); the command line wins.
#
# Writes into DIR:
#   packing.csv   the initial cloud, "x,y,z,r" rows (header line first), in
#                 the coordinates of a vibrotriax cell [0, size]^3: read it
#                 with particles.initial_file and cell.size = size.
#   series.csv    one row every `interval` steps (and step 0), see COLUMNS.
#   params.json   every setting, dt, and the contact constants the run used.
#
# The set-up follows docs/model.md sections 1-4 as far as Yade allows: FrictViscoMat spheres and
# walls (E = 1e8, poisson = kt/kn = 0.3, betan = 0.3, no friction), six box
# walls from aabbWalls whose inner faces are the cube's faces, a
# TriaxialStressController holding all three axes at -P (Yade: tension
# positive) with walls, no local damping, dt = 0.5 PWaveTimeStep().
# Two controller settings are not Yade's defaults, so that the controller
# sees what vibrotriax sees every step: stiffnessUpdateInterval = 1 (default
# 10: the wall stiffness would be refreshed every 10th step only, after step
# 100) and computeStressStrainInterval = 1 (the reported stresses are fresh on
# every step). Both are options.
#
# What to expect (200 spheres, seed 1): the walls close in at up to 3.75
# max_vel (Yade caps the raw correction, then filters it), the first sphere
# touches a wall within ~10 steps, and from step ~450 the walls chatter with
# period 2 steps at about 0.42 max_vel (docs/model.md section 4): per-step forces then swing
# by a factor of ~20, so compare sums or means over even numbers of steps, or
# the same steps in both codes. Runs in ~1 s (interval 25) or ~7 s
# (interval 1) for 3000 steps; Yade is bit-reproducible from run to run.

import argparse
import json
import math
import os
import sys
import time

from yade import pack, utils
import yade

COLUMNS = [
    ("step", "steps done (O.iter after the step)"),
    ("t", "s, simulated time"),
    # Inner faces of the six walls, in the order of vibrotriax's series.
    ("wall_x_low", "m, inner face of the x- wall (box centre + thickness/2)"),
    ("wall_x_high", "m, inner face of the x+ wall (box centre - thickness/2)"),
    ("wall_y_low", "m"),
    ("wall_y_high", "m"),
    ("wall_z_low", "m"),
    ("wall_z_high", "m"),
    # Wall velocities along their axes (the controller's T / dt, signed).
    ("vel_x_low", "m/s"), ("vel_x_high", "m/s"), ("vel_y_low", "m/s"),
    ("vel_y_high", "m/s"), ("vel_z_low", "m/s"), ("vel_z_high", "m/s"),
    # Normal force the spheres exert on each wall, positive outward
    # (O.forces of the last step: the force the controller acted on).
    ("force_x_low", "N"), ("force_x_high", "N"), ("force_y_low", "N"),
    ("force_y_high", "N"), ("force_z_low", "N"), ("force_z_high", "N"),
    # Sum of kn of the wall's contacts with a non-zero force (what
    # TriaxialStressController::updateStiffness computes).
    ("stiffness_x_low", "N/m"), ("stiffness_x_high", "N/m"), ("stiffness_y_low", "N/m"),
    ("stiffness_y_high", "N/m"), ("stiffness_z_low", "N/m"), ("stiffness_z_high", "N/m"),
    # The controller's own stresses, compression positive: minus the mean of
    # its two walls' stress() components. Computed in the last step before the
    # walls moved, i.e. with the face areas at the start of that step.
    ("sigma_x", "Pa"), ("sigma_y", "Pa"), ("sigma_z", "Pa"),
    ("mean_stress", "Pa, -TriaxialStressController.meanStress"),
    ("porosity", "1, the controller's"),
    ("contacts_pair", "real sphere-sphere interactions"),
    ("contacts_wall", "real sphere-wall interactions"),
    ("shear_force", "N, sum of |shearForce| over the real sphere-sphere interactions"),
    ("kinetic_energy", "J, translational + rotational, spheres"),
    ("unbalanced_force", "1, utils.unbalancedForce() (NaN without contacts)"),
]

OPTIONS = [
    # name, type, default, help
    ("out", str, "yade-compaction", "output directory (created)"),
    ("n", int, 200, "number of spheres"),
    ("seed", int, 1, "seed of makeCloud"),
    ("steps", int, 3000, "steps to run"),
    ("interval", int, 25, "steps between logged rows"),
    ("size", float, 0.17, "m, side of the initial cube [0, size]^3"),
    ("radius", float, 0.01, "m, sphere radius (all equal)"),
    ("young", float, 1e8, "Pa, E of spheres and walls"),
    ("poisson", float, 0.3, "Yade's poisson: kt/kn (E_T/E_N)"),
    ("betan", float, 0.3, "normal damping ratio of spheres and walls"),
    ("density", float, 1000.0, "kg/m^3"),
    ("pressure", float, 40e3, "Pa, target stress on every axis (compression)"),
    ("max_vel", float, 1.0, "m/s, TriaxialStressController.max_vel"),
    ("stress_damping", float, 0.25, "TriaxialStressController.stressDamping"),
    ("damping", float, 0.0, "NewtonIntegrator.damping (Cundall local damping)"),
    ("dt_fraction", float, 0.5, "dt = fraction * PWaveTimeStep()"),
    ("stiffness_interval", int, 1, "TriaxialStressController.stiffnessUpdateInterval"),
    ("stress_interval", int, 1, "TriaxialStressController.computeStressStrainInterval"),
    # A power of two: box centre +- thickness/2 is then the face exactly for
    # the faces at 0 and to the last bit for the others.
    ("thickness", float, 2.0 ** -8, "m, wall box thickness"),
    ("gap", float, 0.0, "m, the cloud fills [gap, size - gap]^3 (spheres at least gap from the walls)"),
    # The shear from a given state at rest.
    ("packing", str, "", "x,y,z,r CSV to start from instead of makeCloud"),
    ("box", str, "", "the walls' inner faces x0,x1,y0,y1,z0,z1 (default: [0, size]^3)"),
    ("friction", float, 0.0, "tan of the spheres' friction angle (the walls': 0)"),
    ("strain_rate", float, 0.0, "1/s, compression rate of the z walls (0: z stress-controlled too)"),
    ("strain_damping", float, 0.0, "TriaxialStressController.strainDamping (its default: 0.99)"),
    ("perturb_ulp", int, 0, "move the first sphere that touches another along x by this many ulps"),
]


def parse_arguments(argv):
    parser = argparse.ArgumentParser(
        prog="yade -n -x triaxial_cell.py",
        description="A triaxial cell in Yade, logged for comparison with vibrotriax.")
    for name, kind, default, text in OPTIONS:
        env = os.environ.get("VT_YADE_" + name.upper())
        value = kind(env) if env is not None else default
        parser.add_argument("--" + name.replace("_", "-"), dest=name, type=kind, default=value,
                            help="%s (default %s)" % (text, value))
    return parser.parse_args(argv)


def real_interactions():
    return [i for i in O.interactions if i.isReal]


def build(a):
    """The scene; returns the wall ids in TriaxialStressController order."""
    O.reset()
    sphere_mat = O.materials.append(FrictViscoMat(
        young=a.young, poisson=a.poisson, density=a.density,
        frictionAngle=math.atan(a.friction), betan=a.betan, label="spheres"))
    wall_mat = O.materials.append(FrictViscoMat(
        young=a.young, poisson=a.poisson, density=a.density, frictionAngle=0.0,
        betan=a.betan, label="walls"))
    # Walls first: ids 0..5 are x-, x+, y-, y+, z-, z+, which are the
    # controller's default left, right, bottom, top, back, front ids.
    lo, hi = Vector3(0, 0, 0), Vector3(a.size, a.size, a.size)
    if a.box:
        faces = [float(v) for v in a.box.split(",")]
        lo, hi = Vector3(faces[0], faces[2], faces[4]), Vector3(faces[1], faces[3], faces[5])
    walls = utils.aabbWalls([lo, hi], thickness=a.thickness, material=wall_mat)
    wall_ids = O.bodies.append(walls)
    if a.packing:
        with open(a.packing) as f:
            next(f)
            for line in f:
                x, y, z, r = (float(v) for v in line.split(","))
                O.bodies.append(utils.sphere((x, y, z), r, material=sphere_mat))
    else:
        cloud = pack.SpherePack()
        g = Vector3(a.gap, a.gap, a.gap)
        made = cloud.makeCloud(lo + g, hi - g, rMean=a.radius, rRelFuzz=0.0, num=a.n, seed=a.seed)
        if made != a.n:
            raise RuntimeError("makeCloud placed %d of %d spheres: lower --n or raise --size"
                               % (made, a.n))
        cloud.toSimulation(material=sphere_mat)
    if a.perturb_ulp:
        # The first sphere touching another: a rattler at rest would carry
        # the change nowhere.
        spheres = [b for b in O.bodies if b.id not in wall_ids]
        touching = next(b for b in spheres if any(
            o is not b and (o.state.pos - b.state.pos).norm() < o.shape.radius + b.shape.radius
            for o in spheres))
        first = touching.state
        x = first.pos[0]
        for _ in range(abs(a.perturb_ulp)):
            x = math.nextafter(x, math.inf if a.perturb_ulp > 0 else -math.inf)
        first.pos = Vector3(x, first.pos[1], first.pos[2])

    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
            [Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys()],
            [Law2_ScGeom_FrictViscoPhys_CundallStrackVisco()]),
        # z strain-controlled (stressMask bit 4 off) at goal3 = -rate: Yade's
        # back wall moves at -normal 0.5 goal3 depth, inward.
        TriaxialStressController(
            label="triax", internalCompaction=False, stressMask=3 if a.strain_rate else 7,
            goal1=-a.pressure, goal2=-a.pressure,
            goal3=-a.strain_rate if a.strain_rate else -a.pressure,
            strainDamping=a.strain_damping,
            max_vel=a.max_vel, stressDamping=a.stress_damping, thickness=a.thickness,
            stiffnessUpdateInterval=a.stiffness_interval,
            computeStressStrainInterval=a.stress_interval),
        NewtonIntegrator(damping=a.damping, gravity=(0, 0, 0)),
    ]
    O.dt = a.dt_fraction * utils.PWaveTimeStep()
    return list(wall_ids)


def write_packing(path, wall_ids):
    with open(path, "w") as f:
        f.write("x,y,z,r\n")
        for b in O.bodies:
            if b.id in wall_ids:
                continue
            p = b.state.pos
            f.write("%.17g,%.17g,%.17g,%.17g\n" % (p[0], p[1], p[2], b.shape.radius))


def row(a, wall_ids, triax):
    half = 0.5 * a.thickness
    faces, vels, forces = [], [], []
    for w, wid in enumerate(wall_ids):
        axis, high = w // 2, w % 2 == 1
        state = O.bodies[wid].state
        faces.append(state.pos[axis] + (-half if high else half))
        vels.append(state.vel[axis])
        f = O.forces.f(wid)[axis]
        forces.append(f if high else -f)
    stiffness = [0.0] * 6
    pairs = wall_contacts = 0
    shear_force = 0.0
    where = {wid: w for w, wid in enumerate(wall_ids)}
    for i in real_interactions():
        w = where.get(i.id1, where.get(i.id2))
        if w is None:
            pairs += 1
            shear_force += i.phys.shearForce.norm()
            continue
        wall_contacts += 1
        if i.phys.normalForce.norm() != 0.0:
            stiffness[w] += i.phys.kn
    # stress(k) is per wall, tension positive: the x walls are 0 and 1, etc.
    sigma = [-0.5 * (triax.stress(2 * k)[k] + triax.stress(2 * k + 1)[k]) for k in range(3)]
    kinetic = 0.0
    for b in O.bodies:
        if b.id in where:
            continue
        s = b.state
        kinetic += 0.5 * s.mass * s.vel.squaredNorm() + 0.5 * s.angVel.dot(
            Vector3(s.inertia[0] * s.angVel[0], s.inertia[1] * s.angVel[1],
                    s.inertia[2] * s.angVel[2]))
    unbalanced = utils.unbalancedForce() if pairs + wall_contacts > 0 else float("nan")
    return ([O.iter, O.time] + faces + vels + forces + stiffness + sigma +
            [-triax.meanStress, triax.porosity, pairs, wall_contacts, shear_force, kinetic,
             unbalanced])


def contact_constants(wall_ids):
    """kn, ks, cn of the real interactions, as the installed Yade computed them."""
    found = {}
    for i in real_interactions():
        kind = "wall" if (i.id1 in wall_ids or i.id2 in wall_ids) else "pair"
        found.setdefault(kind, set()).add((i.phys.kn, i.phys.ks, i.phys.cn))
    return {k: [{"kn": kn, "ks": ks, "cn": cn} for kn, ks, cn in sorted(v)]
            for k, v in found.items()}


def main(argv):
    a = parse_arguments(argv)
    os.makedirs(a.out, exist_ok=True)
    started = time.time()
    wall_ids = build(a)
    triax = [e for e in O.engines if isinstance(e, TriaxialStressController)][0]
    write_packing(os.path.join(a.out, "packing.csv"), wall_ids)
    mass = a.density * 4.0 / 3.0 * math.pi * a.radius ** 3
    constants = {}
    with open(os.path.join(a.out, "series.csv"), "w") as f:
        f.write(",".join(name for name, _ in COLUMNS) + "\n")
        values = row(a, wall_ids, triax)
        f.write(",".join("%.17g" % v for v in values) + "\n")
        while O.iter < a.steps:
            # O.step() runs one iteration synchronously; O.run(n, True)
            # costs ~40 ms of polling per call.
            for _ in range(min(a.interval, a.steps - O.iter)):
                O.step()
            f.write(",".join("%.17g" % v for v in row(a, wall_ids, triax)) + "\n")
            for kind, v in contact_constants(wall_ids).items():
                constants.setdefault(kind, v)
    elapsed = time.time() - started
    params = {
        "yade_version": yade.config.version,
        "options": vars(a),
        "dt": O.dt,
        "pwave_time_step": utils.PWaveTimeStep(),
        "sphere_mass": O.bodies[len(wall_ids)].state.mass,
        "friction": math.tan(math.atan(a.friction)),
        "expected": {
            "kn": a.young * a.radius,
            "ks": a.poisson * a.young * a.radius,
            "cn_pair": 2.0 * a.betan * math.sqrt(0.5 * mass * a.young * a.radius),
            "cn_wall": 2.0 * a.betan * math.sqrt(mass * a.young * a.radius),
        },
        "measured_contact_constants": constants,
        "wall_ids": wall_ids,
        "wall_box_centres_initial": [[-0.5 * a.thickness, a.size + 0.5 * a.thickness]] * 3,
        "engines": [type(e).__name__ for e in O.engines],
        "triax": {k: triax.dict()[k] for k in (
            "stiffnessUpdateInterval", "computeStressStrainInterval", "stressDamping",
            "max_vel", "goal1", "goal2", "goal3", "stressMask", "internalCompaction",
            "thickness", "strainDamping")},
        "collider_verletDist": O.engines[1].verletDist,
        "columns": dict(COLUMNS),
        "steps_done": O.iter,
        "wall_seconds": elapsed,
    }
    with open(os.path.join(a.out, "params.json"), "w") as f:
        json.dump(params, f, indent=1, sort_keys=True)
    print("triaxial_cell: %d spheres, %d steps, dt = %.6g s, %.1f s wall; wrote %s"
          % (a.n, O.iter, O.dt, elapsed, a.out))


main(sys.argv[1:])
