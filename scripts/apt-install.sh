#!/usr/bin/env bash
# Installs Debian packages without recommends, waiting for another apt run's
# lock instead of failing: the install step shared by install-paraview.sh,
# install-yade.sh and perf/vs_lammps.sh (each probes first, and again after).
#
#   scripts/apt-install.sh CALLER PACKAGE...   (CALLER names it in messages)
set -euo pipefail
caller=$1
shift
if [[ $(id -u) -ne 0 ]]; then
  echo "$caller: $* missing or not working; run as root, or install them" >&2
  exit 1
fi
echo "$caller: installing $* (no recommends)"
export DEBIAN_FRONTEND=noninteractive
apt-get -o DPkg::Lock::Timeout=900 update -qq
apt-get -o DPkg::Lock::Timeout=900 install -y -qq --no-install-recommends "$@" >/dev/null
