#!/usr/bin/env bash
# The reference experiment with the default config: installs, builds, runs.
# Extra arguments go to `vibrotriax run` (e.g. --threads 1, --set key=value).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
exec ./build/vibrotriax run configs/paper.toml --out runs/paper --force "$@"
