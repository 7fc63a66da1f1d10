#!/usr/bin/env bash
# The cost of a particle-step in a periodic cell against the walls' (perf/
# variants.sh): the lattice at 10^3, 10^4 and 10^5 spheres (in the periodic
# cell every sphere, the outer ones too, has its six neighbours, through the
# faces) and the reference workload (each boundary's own point A).
#
#   perf/boundary.sh [--binary build/vibrotriax] [--rounds 3] [--threads 1]
#
# Check the machine is otherwise idle first (uptime).
set -euo pipefail
cd "$(dirname "$0")/.."
exec perf/variants.sh "$@" walls "periodic:--set cell.boundary=periodic"
