#!/usr/bin/env bash
# Install the peers of the benchmark (bench/peers/run.sh): LAMMPS and LIGGGHTS from Debian 12,
# plus GNU time for peak memory. Bench only: the build and the tests need none of these, so
# they are not in .ci/deps. Runs as root or via sudo; installs only what is missing.
set -euo pipefail
pkgs=(lammps liggghts time python3)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "bench/peers/install.sh: all present (${pkgs[*]})"
else
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo=sudo
  $sudo apt-get update
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi
# LAMMPS must have GRANULAR (pair granular, fix wall/gran); LIGGGHTS the cdt rolling model.
{ lmp -h 2>&1 || true; } | grep -c 'GRANULAR' >/dev/null || { echo "install.sh: this lmp lacks the GRANULAR package" >&2; exit 1; }
{ liggghts -log none -h 2>&1 || true; } | grep -c 'cdt' >/dev/null || { echo "install.sh: this liggghts lacks rolling_friction cdt" >&2; exit 1; }
