#!/usr/bin/env bash
# The reference experiment with the default config: installs, builds the CLI
# (not the test suite), runs it into runs/paper, continues its point A
# without vibration into runs/paper-novib (the reference curve, about a
# second: the shear past A only), and draws the figures into
# runs/paper/figures. Extra arguments go to `vibrotriax run` (e.g.
# --threads 1, --set key=value).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh vibrotriax
./build/vibrotriax run configs/paper.toml --out runs/paper --force "$@"
./build/vibrotriax run --from-checkpoint runs/paper/checkpoints/point-A.h5 \
  --set vibration.enabled=false --out runs/paper-novib --force --quiet >/dev/null
exec ./build/vibrotriax plot runs/paper --novib runs/paper-novib
