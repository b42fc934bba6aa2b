#!/usr/bin/env bash
# The belt box with psi = 0 (mu_r = 0) against psi = 20 deg (mu_r = 0.364): the comparison
# of docs/rolling.md ("The belt box, psi = 0 against 20 deg"), five paired seeds, with
# --preset fast (studies/belt_vortex/scenarios/belt_vortex.cfg, about 21 000 grains). Its folder
# and settings are bench/ab/seeds.sh's (LOADING, STEADY as there), so after that script this
# one runs nothing and prints the table; alone it costs five seeds.
#
#   LOADING=3 STEADY=0.4 bench/ab/belt_psi.sh   # what docs/rolling.md quotes
#   SMALL=1 bench/ab/belt_psi.sh                # the reduced box (belt_vortex_small.cfg)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${GRANITE:-$root/build/granite}
if [ -n "${SMALL:-}" ]; then
    scene=$root/studies/belt_vortex/scenarios/belt_vortex_small.cfg
    work=${WORK:-$root/build/bench-ab-small}
else
    scene=$root/studies/belt_vortex/scenarios/belt_vortex.cfg
    work=${WORK:-$root/build/bench-ab-seeds}/ab
fi
extra=()
if [ -n "${LOADING:-}" ]; then extra+=(--set "stages.loading.duration=$LOADING"); fi
if [ -n "${STEADY:-}" ]; then extra+=(--steady-from "$STEADY"); fi
"$granite" ab "$scene" psi0:contact.rolling.mu_r=0 psi20:contact.rolling.mu_r=0.364 \
    --preset fast --seeds "${SEEDS:-5}" -o "$work" "${extra[@]}" \
    --observe particles,sigma_n,ratios,floor_share,flow -q
