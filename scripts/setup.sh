#!/usr/bin/env bash
# Set up what granwaves and its tests need on a fresh Debian/Ubuntu machine:
#   system packages: slurm-wlm and munge (the sweep tests start a real one-node SLURM
#   cluster), liggghts (the LIGGGHTS engine); then the virtualenv with the test extra.
# Used by the README's test command and by .ci/run. A missing daemon is installed here,
# never skipped in the tests. VENV=path chooses another virtualenv (default .venv).
set -euo pipefail
cd "$(dirname "$0")/.."
export PIP_DISABLE_PIP_VERSION_CHECK=1

APT_PACKAGES=(slurm-wlm munge liggghts)

missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" \
    || missing+=("$pkg")
done
if ((${#missing[@]})); then
  if [ "$(id -u)" -eq 0 ]; then sudo=(); else sudo=(sudo); fi
  echo "setup: installing ${missing[*]} (apt-get)"
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq "${missing[@]}" >/dev/null
fi
for daemon in slurmctld slurmd munged; do
  command -v "$daemon" >/dev/null || PATH="$PATH:/usr/sbin"
  command -v "$daemon" >/dev/null || { echo "setup: $daemon still missing" >&2; exit 1; }
done

VENV=${VENV:-.venv}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/pip" install -q ".[test]"
echo "setup: done ($VENV)"
