#!/usr/bin/env bash
# The cost of a particle-step with each contact law against the linear
# law's (perf/variants.sh): the lattice at 10^3, 10^4 and 10^5 spheres and
# the reference workload, the laws timed in turns.
#
#   perf/contact_laws.sh [--binary build/vibrotriax] [--rounds 3] [--threads 1]
#
# Check the machine is otherwise idle first (uptime).
set -euo pipefail
cd "$(dirname "$0")/.."
hertz="--set particles.contact_law=hertz_mindlin --set particles.restitution=0.37"
exec perf/variants.sh "$@" linear "hertz_mindlin:$hertz" \
  "rolling:--set particles.rolling_friction=0.1" \
  "hertz_rolling:$hertz --set particles.rolling_friction=0.1"
