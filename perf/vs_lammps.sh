#!/usr/bin/env bash
# vibrotriax against LAMMPS on the same confined simple-cubic lattice of
# equal spheres (the `bench --workload lattice` of src/setup/lattice_pack.cpp), in
# one script, so that both see the same machine: for each N the two codes run
# in alternating processes (vibrotriax LAMMPS vibrotriax LAMMPS ...), each
# process keeping the fastest of 3 timed runs after a warm-up, and each code
# the fastest of its processes. Prints particle-steps/s of both and the ratio
# vibrotriax / LAMMPS, per N; then, per N, what the two codes saw (atoms,
# pair and wall contacts, LAMMPS's neighbour statistics), which must be the
# intact lattice or the script stops.
#
#   perf/vs_lammps.sh [--sizes "1000 10648 100000 1000000"] [--processes P]
#                     [--steps-scale X]
#
# N is rounded to the nearest cube n^3, as the bench does. Timed steps per
# run are X * 1e7 / N (10000 at 10^3, 100 at ~10^5, 10 at 10^6: ~0.3 s per
# vibrotriax run, ~1.2 s per LAMMPS run at the speeds of issue 16; a process
# is a warm-up of a tenth of that (at least 5 steps) and 3 timed runs, plus
# its setup). One thread on both sides: `bench --threads 1` and
# OMP_NUM_THREADS=1, LAMMPS without a suffix (Debian's build has no OPENMP
# package anyway) and without mpirun (one MPI rank).
#
# LAMMPS is Debian's `lammps` package (20220106, "29 Sep 2021 - Update 2";
# binary lmp), installed here when missing: as root, apt-get without
# recommends, idempotent (no apt run when lmp exists). LAMMPS's time is its
# own "Loop time" of each timed `run` (setup, including the neighbour build,
# excluded, as the bench's warm-up excludes ours), particle-steps/s =
# N S / loop time. vibrotriax's is `bench`'s particle_steps_per_second.
#
# How the LAMMPS input (written below, per N) matches vibrotriax's lattice:
#   same:   N, radius r = 0.01 m, density 1000 kg/m^3, spacing 2r - 4 um (every
#           face neighbour overlaps by 4 um, 6 contacts per sphere counting
#           the walls), six fixed planar walls at 0 and L = 2 (r - 4 um) +
#           (n - 1) spacing (wall overlap 4 um, lattice_wall_overlap), no
#           gravity, dt = 0.5 r sqrt(rho / E) (checked against the bench's
#           dt), random velocity components uniform in +-1e-4 m/s, zero spins;
#           the linear law of docs/model.md section 2 / contact_law.hpp: k_n = E r = 1e6 N/m
#           (gran/hooke's Kn is a plain spring constant, force/distance,
#           independent of the radius), k_t = 0.3 k_n, normal dashpot
#           c_n = 2 beta_n sqrt(m_eff k_n) (LAMMPS's damping force is
#           m_eff gamma_n v_n, so gamma_n = 2 beta_n sqrt(k_n / m_eff), m_eff
#           the reduced mass m/2 between spheres and the sphere's mass m
#           against a wall: two gamma_n, the wall's in its fix), no
#           tangential damping (gamma_t 0, dampflag 0), Coulomb cap
#           mu |F_n| on the total normal force (dashpot included) with
#           mu = 0.3 between spheres and 0 on the walls (cell.wall_friction),
#           the walls' tangential state kept as ours is (hooke/history, not
#           the cheaper history-free hooke), normal force not clipped;
#           Verlet skin 0.1 r added to the contact distance, rebuild when a
#           sphere moved more than half of it (neither code rebuilds during
#           the timed steps: the contacts never open).
#   not:    Cundall's local damping (0.2 in vibrotriax): LAMMPS 29Sep2021 has
#           none (fix viscous is a viscous drag, not the same), so LAMMPS's
#           integrator does a little less work. The integrator itself
#           (LAMMPS nve/sphere: velocity Verlet, two passes over the atoms;
#           vibrotriax: leapfrog, one pass fused with the force sum). The
#           tangential history: LAMMPS keeps a shear displacement, projected
#           onto the contact plane, and forces from full radii; vibrotriax a
#           shear force, also turned with the pair's mean spin, and branch
#           lengths r - u_n / 2. LAMMPS also does, as users run it, its
#           default atom sorting every 1000 steps, thermo output on the
#           first and last step, and the walls as three fixes (x, y, z),
#           each looping over all atoms. So the trajectories are not the same
#           to the bit, only the work per step is comparable.
set -euo pipefail
cd "$(dirname "$0")/.."
usage='usage: perf/vs_lammps.sh [--sizes "N ..."] [--processes P] [--steps-scale X]'
sizes="1000 10648 100000 1000000" processes=5 scale=1
while (($#)); do
  case $1 in
    --sizes) sizes=${2:?$usage}; shift ;;
    --processes) processes=${2:?$usage}; shift ;;
    --steps-scale) scale=${2:?$usage}; shift ;;
    -h|--help) echo "$usage"; exit 0 ;;
    *) echo "perf/vs_lammps.sh: unknown option $1" >&2; echo "$usage" >&2; exit 2 ;;
  esac
  shift
done
py=/usr/bin/python3
vt=${VIBROTRIAX:-build/vibrotriax}
[[ -x $vt ]] || { echo "perf/vs_lammps.sh: $vt is not built (scripts/build.sh)" >&2; exit 1; }
export OMP_NUM_THREADS=1

# --- LAMMPS: Debian's package, installed when missing -----------------------
find_lmp() {
  local b
  for b in ${LMP:-} lmp lmp_serial lmp_stable; do
    command -v "$b" >/dev/null 2>&1 && { command -v "$b"; return 0; }
  done
  return 1
}
probe_lmp() {  # the styles the input needs are compiled in
  local help
  help=$("$1" -h </dev/null 2>/dev/null) || return 1
  grep -qw 'gran/hooke/history' <<<"$help" && grep -qw GRANULAR <<<"$help"
}
if ! lmp=$(find_lmp) || ! probe_lmp "$lmp"; then
  scripts/apt-install.sh perf/vs_lammps.sh lammps
  if ! lmp=$(find_lmp) || ! probe_lmp "$lmp"; then
    echo "perf/vs_lammps.sh: still no lmp with gran/hooke/history after the install" >&2
    exit 1
  fi
fi
lmp_version=$("$lmp" -h </dev/null 2>/dev/null | sed -n 's/^Large-scale [^-]* - \(.*[^ ]\) *$/\1/p' | head -n1)
deb_version=$(dpkg-query -W -f='${Version}' lammps 2>/dev/null || echo "not from dpkg")

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# The lattice and the law, from the defaults vibrotriax's bench uses
# (config.hpp: particles.*, integrator.*, cell.*; lattice_pack.hpp).
# Prints: n N steps warmup, then the LAMMPS numbers as name=value lines.
parameters() {
  "$py" - "$1" "$scale" <<'EOF'
import math, sys
wanted, scale = int(sys.argv[1]), float(sys.argv[2])
# lattice_side_for: the n whose cube is nearest (the lower n on a tie).
below = int(round(wanted ** (1 / 3)))
n = min(range(max(1, below - 1), below + 2), key=lambda k: (abs(k ** 3 - wanted), k))
N = n ** 3
steps = max(1, round(scale * 1e7 / N))
warmup = max(5, steps // 10)
r, E, E_wall, rho = 0.01, 1e8, 1e8, 1000.0
tangential_ratio, beta, mu, mu_wall = 0.3, 0.3, 0.3, 0.0
pair_overlap, skin = 4e-6, 0.1 * r
series = lambda a, b: 2 * a * b / (a + b)
kn, kn_wall = series(E * r, E * r), series(E_wall * r, E * r)
mass = rho * 4 / 3 * math.pi * r ** 3
wall_overlap = pair_overlap * kn / kn_wall
spacing = 2 * r - pair_overlap
first = r - wall_overlap
values = dict(
    L=2 * first + (n - 1) * spacing, spacing=spacing, origin=first / spacing,
    diameter=2 * r, density=rho, r=r,
    kn=kn, kt=tangential_ratio * kn, gn=2 * beta * math.sqrt(kn / (mass / 2)), mu=mu,
    kn_wall=kn_wall, kt_wall=tangential_ratio * kn_wall,
    gn_wall=2 * beta * math.sqrt(kn_wall / mass), mu_wall=mu_wall,
    skin=skin, dt=0.5 * r * math.sqrt(rho / E), v=1e-4,
    pairs=3 * n * n * (n - 1), walls=6 * n * n)
print(n, N, steps, warmup)
for k, v in values.items():
    print(f"{k}={v!r}")
EOF
}

# The LAMMPS input for one N into file $1, from n, N, steps, warmup and the
# parameters' name=value lines in P.
write_input() {
  cat >"$1" <<EOF
# vibrotriax's lattice workload (src/setup/lattice_pack.cpp) in LAMMPS, written by
# perf/vs_lammps.sh: ${n}^3 = $N spheres, what matches and what does not is
# in the script's header.
units           si
dimension       3
atom_style      sphere
boundary        f f f
comm_modify     vel yes
region          box block 0 ${P[L]} 0 ${P[L]} 0 ${P[L]} units box
create_box      1 box
# Lattice constant in distance units (units si); the points at
# (i + origin) spacing: the first centre r - 4 um from the low walls.
lattice         sc ${P[spacing]} origin ${P[origin]} ${P[origin]} ${P[origin]}
create_atoms    1 box
set             type 1 diameter ${P[diameter]}
set             type 1 density ${P[density]}
# Components uniform in +-v, one stream per component.
variable        vx atom ${P[v]}*(2.0*random(0.0,1.0,4711)-1.0)
variable        vy atom ${P[v]}*(2.0*random(0.0,1.0,4712)-1.0)
variable        vz atom ${P[v]}*(2.0*random(0.0,1.0,4713)-1.0)
velocity        all set v_vx v_vy v_vz units box
# Kn Kt gamma_n gamma_t xmu dampflag: k_n, 0.3 k_n, 2 beta sqrt(k_n / (m/2)),
# no tangential damping, mu 0.3.
pair_style      gran/hooke/history ${P[kn]} ${P[kt]} ${P[gn]} 0.0 ${P[mu]} 0
pair_coeff      * *
fix             integrate all nve/sphere
# The walls: m_eff = m, so gamma_n = 2 beta sqrt(k_n / m); frictionless.
fix             wall_x all wall/gran hooke/history ${P[kn_wall]} ${P[kt_wall]} ${P[gn_wall]} 0.0 ${P[mu_wall]} 0 xplane 0.0 ${P[L]}
fix             wall_y all wall/gran hooke/history ${P[kn_wall]} ${P[kt_wall]} ${P[gn_wall]} 0.0 ${P[mu_wall]} 0 yplane 0.0 ${P[L]}
fix             wall_z all wall/gran hooke/history ${P[kn_wall]} ${P[kt_wall]} ${P[gn_wall]} 0.0 ${P[mu_wall]} 0 zplane 0.0 ${P[L]}
neighbor        ${P[skin]} bin
neigh_modify    delay 0 every 1 check yes
timestep        ${P[dt]}
thermo_style    custom step atoms ke
thermo          0
run             $warmup
run             $steps
run             $steps
run             $steps
# After the timed runs: contacts between spheres (contact/atom counts each at
# both) and with the walls (centres closer than r to a wall).
compute         contacts all contact/atom
compute         pair_contacts all reduce sum c_contacts
variable        touching atom (x<${P[r]})+(x>${P[L]}-${P[r]})+(y<${P[r]})+(y>${P[L]}-${P[r]})+(z<${P[r]})+(z>${P[L]}-${P[r]})
compute         wall_contacts all reduce sum v_touching
thermo_style    custom step atoms c_pair_contacts c_wall_contacts ke
run             0 post no
print           "CHECK atoms \$(atoms) pair_contacts \$(c_pair_contacts/2) wall_contacts \$(c_wall_contacts)"
EOF
}

run_lammps() {  # fastest particle-steps/s of the timed runs; the log in $scratch/lammps.log
  local log=$scratch/lammps.log
  if ! "$lmp" -nocite -in "$scratch/in.lattice" -log "$log" -screen none </dev/null ||
     grep -q '^ERROR' "$log"; then
    echo "perf/vs_lammps.sh: LAMMPS failed at N = $N; the end of its log:" >&2
    tail -n 20 "$log" >&2
    exit 1
  fi
  # "Loop time of T on 1 procs for S steps with N atoms": the warm-up, the
  # 3 timed runs (the 2nd to 4th such line), the run 0.
  awk -v steps="$steps" -v n="$N" '
    /^Loop time of/ && ++k >= 2 && k <= 4 && $9 == steps && $12 == n {
      t = $4; if (best == "" || t < best) best = t; timed++ }
    END { if (timed != 3 || best <= 0) exit 1; printf "%.6g\n", n * steps / best }' "$log"
}

speed() { "$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["particle_steps_per_second"])' "$1"; }
field() { "$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"; }
fail() { echo "perf/vs_lammps.sh: N = $N: $*" >&2; exit 1; }

echo "vibrotriax = $vt ($("$vt" --version 2>/dev/null | head -n1), $(git describe --always --dirty 2>/dev/null || echo unknown))"
echo "LAMMPS     = $lmp (LAMMPS $lmp_version, Debian package $deb_version), pair gran/hooke/history + fix wall/gran"
echo "one thread each, fastest of $processes alternating processes x 3 runs, steps = $scale x 1e7 / N"
uptime
printf '%10s %8s %18s %18s %8s\n' N steps "vibrotriax p-st/s" "LAMMPS p-st/s" ratio
checks=()
declare -A P
for wanted in $sizes; do
  {
    read -r n N steps warmup
    while IFS='=' read -r name value; do P[$name]=$value; done
  } < <(parameters "$wanted")
  write_input "$scratch/in.lattice"
  best_vt=0 best_lmp=0
  for ((p = 1; p <= processes; p++)); do
    "$vt" bench --workload lattice --particles "$N" --steps "$steps" --warmup "$warmup" \
      --repeat 3 --threads 1 --json "$scratch/vt.json" >/dev/null
    s=$(speed "$scratch/vt.json")
    best_vt=$("$py" -c "print(max($best_vt, $s))")
    s=$(run_lammps) || fail "could not read the Loop time lines of the LAMMPS log"
    best_lmp=$("$py" -c "print(max($best_lmp, $s))")
    if ((p == 1)); then
      # Both codes on the intact lattice, with the same dt.
      j=$scratch/vt.json
      [[ $(field "$j" particles) == "$N" ]] || fail "vibrotriax ran $(field "$j" particles) particles"
      vt_pairs=$(field "$j" contacts) vt_walls=$(field "$j" wall_contacts)
      [[ $vt_pairs == "${P[pairs]}" && $vt_walls == "${P[walls]}" ]] ||
        fail "vibrotriax saw $vt_pairs pair and $vt_walls wall contacts, not ${P[pairs]} and ${P[walls]}"
      "$py" -c "import sys; sys.exit(abs($(field "$j" dt) / ${P[dt]} - 1) > 1e-12)" ||
        fail "vibrotriax's dt $(field "$j" dt) is not the LAMMPS timestep ${P[dt]}"
      log=$scratch/lammps.log
      read -r _ _ l_atoms _ l_pairs _ l_walls < <(grep '^CHECK' "$log")
      [[ $l_atoms == "$N" ]] || fail "LAMMPS kept $l_atoms atoms"
      [[ $l_pairs == "${P[pairs]}" && $l_walls == "${P[walls]}" ]] ||
        fail "LAMMPS saw $l_pairs pair and $l_walls wall contacts, not ${P[pairs]} and ${P[walls]}"
      # The neighbour statistics of the last timed run (before the run 0).
      neigh=$(awk '/^Total # of neighbors/ {t = $NF} /^Ave neighs\/atom/ {a = $NF}
                   /^Neighbor list builds/ {b = $NF} /^Dangerous builds/ {d = $NF; exit}
                   END {printf "%s neighbours (%s per atom), %s builds, %s dangerous", t, a, b, d}' \
              <(awk '/^Loop time of/ {k++} k == 4' "$log"))
      checks+=("$(printf '%10s  vibrotriax: %s pair + %s wall contacts; LAMMPS: %s atoms, %s pair + %s wall contacts, %s' \
        "$N" "$vt_pairs" "$vt_walls" "$l_atoms" "$l_pairs" "$l_walls" "$neigh")")
    fi
  done
  printf '%10s %8s %18.4g %18.4g %7.2fx\n' "$N" "$steps" "$best_vt" "$best_lmp" \
    "$("$py" -c "print($best_vt / $best_lmp)")"
done
echo
echo "the lattice held in both (first process of each N; LAMMPS's neighbour stats of its last timed run):"
printf '%s\n' "${checks[@]}"
