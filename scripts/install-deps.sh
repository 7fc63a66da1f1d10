#!/usr/bin/env bash
# Installs the Debian 12 packages vibrotriax needs to build, test and plot.
# Idempotent: skips apt entirely when everything is already present.
set -euo pipefail
packages=(cmake g++ make pkg-config libeigen3-dev libhdf5-dev libfmt-dev
          libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libseccomp-dev libgtest-dev
          libbenchmark-dev
          python3-h5py python3-numpy python3-matplotlib)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  if [[ $(id -u) -ne 0 ]]; then
    echo "install-deps: missing packages: ${missing[*]} (run as root, or install them)" >&2
    exit 1
  fi
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
