#!/usr/bin/env bash
# Installs Debian's LAMMPS (29 Sep 2021, update 2, on Debian 12), the oracle of the
# Hertz-Mindlin law (tests/external/lammps/; ctest label lammps): `lmp` with
# the GRANULAR package (pair_style granular). Idempotent: when lmp lists
# pair_style granular, apt is not run.
set -euo pipefail
# (lmp -h read whole before grep: grep -q would stop it with SIGPIPE.)
probe() {
  command -v lmp >/dev/null 2>&1 || return 1
  local help
  help=$(lmp -h 2>/dev/null) && grep -qw granular <<<"$help"
}
if ! probe; then
  "$(dirname "$0")/apt-install.sh" install-lammps lammps
  if ! probe; then
    echo "install-lammps: lmp does not list pair_style granular after the install:" >&2
    lmp -h >&2 || true
    exit 1
  fi
fi
echo "install-lammps: LAMMPS $(lmp -h 2>/dev/null | sed -n 's/^Large-scale [^-]* - //p') ready: lmp -in INPUT"
