#!/usr/bin/env bash
# The reference experiment with the default config: installs, builds the CLI
# (not the test suite), runs it into runs/paper and draws its figures into
# runs/paper/figures. Extra arguments go to `vibrotriax run` (e.g.
# --threads 1, --set key=value).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh vibrotriax
./build/vibrotriax run configs/paper.toml --out runs/paper --force "$@"
exec ./build/vibrotriax plot runs/paper
