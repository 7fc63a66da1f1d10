#!/usr/bin/env bash
# Installs Debian's Yade (2023.02a on Debian 12), the code the study used,
# for the step-for-step comparison test (tests/external/yade/; ctest label yade).
# --no-install-recommends is already the least that runs: everything it
# pulls is a hard dependency of libyade (about 170 MB to download, 1 GB
# installed; about 90 s here). Headless: `yade -n -x SCRIPT` needs no
# display. Idempotent: when yade runs a one-line script, apt is not run.
set -euo pipefail
script=$(mktemp --suffix=.py)
trap 'rm -f "$script"' EXIT
echo 'print("yade ok")' >"$script"
probe() {
  command -v yade >/dev/null 2>&1 &&
    env -u DISPLAY timeout 300 yade -n -x "$script" </dev/null 2>/dev/null | grep -q 'yade ok'
}
if ! probe; then
  "$(dirname "$0")/apt-install.sh" install-yade yade
  if ! probe; then
    echo "install-yade: yade still does not run a script after the install:" >&2
    env -u DISPLAY yade -n -x "$script" </dev/null >&2 || true
    exit 1
  fi
fi
echo "install-yade: $(yade --version 2>/dev/null | head -n 1) ready: yade -n -x SCRIPT"
