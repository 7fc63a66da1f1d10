# The reference protocol in Yade (Debian 12's yade 2023.02a), built from
# Yade's own engines the way a Yade script runs it: a makeCloud packing in
# six box walls, a frictionless isotropic compaction by
# TriaxialStressController with two caps (max_vel 0.1 m/s, then 0.002 m/s
# once every axis is within 10 % of P), ended when every stress is within
# 1 % of P and unbalancedForce() < 0.01; setContactFriction(atan 0.3); a
# shear at a constant axial strain rate (the reference inertial number) to
# 2 % axial strain with the lateral walls at P (point A); a vibration of the
# axial strain rate A_v sin(2 pi f t) for 0.4 s (point B: the mean sigma_z
# over its last 10 periods). For perf/vs_yade_protocol.sh.
#
#   yade -n -x perf/yade_protocol.py --out DIR [--seed S] [--damping D] [--perturb-ulp K]
#
# Writes DIR/packing.csv (the initial cloud, x,y,z,r in [0, size]^3: the
# same specimen for vibrotriax's particles.initial_file) and DIR/result.json.

import argparse
import json
import math
import os
import sys
import time

from yade import pack, utils
import yade

OPTIONS = [
    ("out", str, "yade-protocol"), ("n", int, 1200), ("seed", int, 1), ("size", float, 0.3),
    ("radius", float, 0.01), ("young", float, 1e8), ("poisson", float, 0.3),
    ("betan", float, 0.3), ("density", float, 1000.0), ("pressure", float, 40e3),
    ("friction", float, 0.3), ("damping", float, 0.0), ("dt_fraction", float, 0.5),
    ("max_vel", float, 0.1), ("approach_max_vel", float, 0.002), ("approach_within", float, 0.1),
    ("stress_tolerance", float, 0.01), ("unbalanced_tolerance", float, 0.01),
    ("max_time", float, 5.0), ("inertial_number", float, 3.16e-5), ("axial_strain", float, 0.02),
    ("shear_max_vel", float, 1.0), ("amplitude", float, 0.735), ("frequency", float, 125.0),
    ("duration", float, 0.4), ("window_periods", float, 10.0), ("strain_damping", float, 0.99),
    ("stiffness_interval", int, 10), ("thickness", float, 2.0 ** -8), ("perturb_ulp", int, 0),
]


def parse(argv):
    p = argparse.ArgumentParser(prog="yade -n -x perf/yade_protocol.py")
    for name, kind, default in OPTIONS:
        p.add_argument("--" + name.replace("_", "-"), dest=name, type=kind, default=default)
    return p.parse_args(argv)


def build(a):
    O.reset()
    spheres = O.materials.append(FrictViscoMat(young=a.young, poisson=a.poisson, density=a.density,
                                               frictionAngle=0.0, betan=a.betan))
    walls = O.materials.append(FrictViscoMat(young=a.young, poisson=a.poisson, density=a.density,
                                             frictionAngle=0.0, betan=a.betan))
    lo, hi = Vector3(0, 0, 0), Vector3(a.size, a.size, a.size)
    wall_ids = O.bodies.append(utils.aabbWalls([lo, hi], thickness=a.thickness, material=walls))
    cloud = pack.SpherePack()
    if cloud.makeCloud(lo, hi, rMean=a.radius, rRelFuzz=0.0, num=a.n, seed=a.seed) != a.n:
        raise RuntimeError("makeCloud could not place %d spheres" % a.n)
    cloud.toSimulation(material=spheres)
    if a.perturb_ulp:  # a sphere's x by some ulps: Yade against itself
        s = O.bodies[len(wall_ids)].state
        x = s.pos[0]
        for _ in range(abs(a.perturb_ulp)):
            x = math.nextafter(x, math.inf if a.perturb_ulp > 0 else -math.inf)
        s.pos = Vector3(x, s.pos[1], s.pos[2])
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                        [Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys()],
                        [Law2_ScGeom_FrictViscoPhys_CundallStrackVisco()]),
        TriaxialStressController(label="triax", internalCompaction=False, stressMask=7,
                                 goal1=-a.pressure, goal2=-a.pressure, goal3=-a.pressure,
                                 max_vel=a.max_vel, thickness=a.thickness,
                                 stiffnessUpdateInterval=a.stiffness_interval,
                                 computeStressStrainInterval=1),
        NewtonIntegrator(damping=a.damping, gravity=(0, 0, 0)),
    ]
    O.dt = a.dt_fraction * utils.PWaveTimeStep()
    return list(wall_ids)


def stresses(triax):
    """sigma_x, y, z, compression positive (the mean of each axis's two walls)."""
    return [-0.5 * (triax.stress(2 * k)[k] + triax.stress(2 * k + 1)[k]) for k in range(3)]


def length(wall_ids, axis, thickness):
    return (O.bodies[wall_ids[2 * axis + 1]].state.pos[axis]
            - O.bodies[wall_ids[2 * axis]].state.pos[axis] - thickness)


def phi(sigma_z, p):
    return math.degrees(math.asin((sigma_z - p) / (sigma_z + p)))


def main(argv):
    a = parse(argv)
    os.makedirs(a.out, exist_ok=True)
    started = time.time()
    wall_ids = build(a)
    with open(os.path.join(a.out, "packing.csv"), "w") as f:
        f.write("x,y,z,r\n")
        for b in O.bodies:
            if b.id not in wall_ids:
                p = b.state.pos
                f.write("%.17g,%.17g,%.17g,%.17g\n" % (p[0], p[1], p[2], b.shape.radius))
    triax = O.engines[3]
    # Compaction, with the second cap latched as a script's second stage.
    approaching = False
    while True:
        O.step()
        error = max(abs(s - a.pressure) / a.pressure for s in stresses(triax))
        if not approaching and error < a.approach_within:
            approaching, triax.max_vel = True, a.approach_max_vel
        if error < a.stress_tolerance and utils.unbalancedForce() < a.unbalanced_tolerance:
            break
        if O.time > a.max_time:
            raise RuntimeError("compaction did not converge in %g s: stress error %.3g" % (O.time, error))
    compaction_steps = O.iter
    pairs = sum(1 for i in O.interactions
                if i.isReal and i.id1 not in wall_ids and i.id2 not in wall_ids)
    compacted = {"porosity": triax.porosity, "coordination": 2.0 * pairs / a.n,
                 "steps": compaction_steps, "sim_seconds": O.time}
    # Shear: friction on (the walls keep theirs), z at the imposed rate.
    utils.setContactFriction(math.atan(a.friction))
    rate = a.inertial_number * math.sqrt(a.pressure / a.density) / (2.0 * a.radius)
    h0 = [length(wall_ids, k, a.thickness) for k in range(3)]
    triax.stressMask, triax.goal3, triax.strainDamping, triax.max_vel = 3, -rate, 0.0, a.shear_max_vel
    while math.log(length(wall_ids, 2, a.thickness) / h0[2]) > -a.axial_strain:
        O.step()
    sigma_a = stresses(triax)[2]
    eps_v_a = sum(math.log(length(wall_ids, k, a.thickness) / h0[k]) for k in range(3))
    # Vibration of the axial strain rate, the rate set at each step's start.
    triax.strainDamping = a.strain_damping
    omega, start = 2.0 * math.pi * a.frequency, O.iter
    steps = int(round(a.duration / O.dt))
    window_start = a.duration - a.window_periods / a.frequency
    window = []
    for k in range(steps):
        t = k * O.dt
        triax.goal3 = -a.amplitude * math.sin(omega * t)
        O.step()
        if (k + 1) * O.dt > window_start:
            window.append(stresses(triax)[2])
    sigma_b = sum(window) / len(window)
    result = {
        "yade_version": yade.config.version, "options": vars(a), "dt": O.dt,
        "end_of_compaction": compacted,
        "phi_A_deg": phi(sigma_a, a.pressure), "phi_B_deg": phi(sigma_b, a.pressure),
        "delta_phi_deg": phi(sigma_b, a.pressure) - phi(sigma_a, a.pressure),
        "eps_v_A": eps_v_a, "steps": O.iter, "wall_seconds": time.time() - started,
    }
    with open(os.path.join(a.out, "result.json"), "w") as f:
        json.dump(result, f, indent=1, sort_keys=True)
    print("yade_protocol: phi_A %.2f, phi_B %.2f deg, %d steps in %.0f s"
          % (result["phi_A_deg"], result["phi_B_deg"], O.iter, result["wall_seconds"]))


main(sys.argv[1:])
