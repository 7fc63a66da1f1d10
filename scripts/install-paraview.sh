#!/usr/bin/env bash
# Installs Debian's ParaView for the ParaView snapshot test
# (tests/external/paraview/paraview_check.py run by pvbatch), the lean way: no
# recommends. python3-paraview is needed as well (paraview alone gives a
# pvbatch without the `paraview` Python package), and h5py for the check's
# independent read of the HDF5 file (pvbatch runs Debian's python3.11).
#
# No X server, EGL or OSMesa is needed: the check only reads data and runs
# Glyph, never renders, so plain `pvbatch` works without DISPLAY and the test
# always calls the one command
#   pvbatch --dr tests/external/paraview/paraview_check.py DIR/snapshots.xdmf
# (Rendering would need one: Debian's build renders through GLX only.)
#
# Idempotent: when pvbatch already imports paraview.simple, numpy and h5py,
# apt is not run at all.
set -euo pipefail
packages=(paraview python3-paraview python3-h5py python3-numpy)

probe() {
  command -v pvbatch >/dev/null 2>&1 &&
    env -u DISPLAY timeout 300 pvbatch --dr -c 'import paraview.simple, numpy, h5py' \
      </dev/null >/dev/null 2>&1
}

if ! probe; then
  "$(dirname "$0")/apt-install.sh" install-paraview "${packages[@]}"
  if ! probe; then
    echo "install-paraview: pvbatch still fails after the install:" >&2
    env -u DISPLAY pvbatch --dr -c 'import paraview.simple, numpy, h5py' </dev/null >&2 || true
    exit 1
  fi
fi
echo "install-paraview: $(pvbatch --version 2>/dev/null | head -n1) ready, headless without" \
     "X: pvbatch --dr tests/external/paraview/paraview_check.py DIR/snapshots.xdmf"
