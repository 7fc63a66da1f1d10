#!/bin/bash
# The viewer path on the real program: Debian's ParaView (pvbatch) opens a
# small run's snapshots.xdmf with the XDMF reader README recommends, and
# tests/external/paraview/paraview_check.py checks every block of every time step
# against snapshots.h5 read with h5py (particle count, positions, radii and
# every point array, the wall corners, the contact pairs, the Glyph recipe).
# Never skips: no pvbatch is a failure (scripts/install-paraview.sh installs
# it; CI runs that in a step of its own).
#
#   VIBROTRIAX=build/vibrotriax tests/external/paraview/paraview_test.sh
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
VIBROTRIAX=${VIBROTRIAX:-$ROOT/build/vibrotriax}
fail() {
  printf 'paraview_test: FAIL: %s\n' "$*" >&2
  exit 1
}
command -v pvbatch >/dev/null ||
  fail "pvbatch not found: ParaView is not installed (run scripts/install-paraview.sh)"
[[ -x $VIBROTRIAX ]] || fail "VIBROTRIAX=$VIBROTRIAX is not an executable"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
# Frames every 10000 steps and at every stage end, with the contact network.
"$VIBROTRIAX" run "$ROOT/configs/small.toml" --out "$scratch/out" --quiet --threads 1 \
  --set output.snapshot_every=10000 --set output.snapshot_stage_ends=true \
  --set output.snapshot_contacts=true || fail "the run failed"
frames=$(/usr/bin/python3 -c 'import h5py, sys; print(len(h5py.File(sys.argv[1])["frames"]))' \
  "$scratch/out/snapshots.h5")
# --dr: no saved ParaView state; DISPLAY unset: the check never renders.
printed=$(env -u DISPLAY pvbatch --dr "$ROOT/tests/external/paraview/paraview_check.py" \
  "$scratch/out/snapshots.xdmf" 2>&1) || fail "pvbatch paraview_check.py failed: $printed"
printf '%s\n' "$printed" | tail -n 3
grep -q "^OK frames=$frames blocks=particles,walls,contacts points=200" <<<"$printed" ||
  fail "expected 'OK frames=$frames blocks=particles,walls,contacts points=200' from the check"
echo "paraview_test: PASS ($frames frames)"
