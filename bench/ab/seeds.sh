#!/usr/bin/env bash
# How the 95 % interval on sigma_n(CD) / sigma_n(AB) narrows with the number of seeds, and
# what a seed costs (docs/accuracy.md, "How many seeds"): granite ab --preset fast on
# (studies/belt_vortex/scenarios/belt_vortex.cfg with E = 1e7 Pa, about 21 000 grains, 8 s of
# belt loading), psi = 0 (mu_r = 0) against psi = 20 deg (mu_r = 0.364, the file's), with
# N = 1, 3, 5 and 10 seeds in one output folder. granite ab keeps every finished run there,
# so each N reuses the smaller one's runs and the whole costs ten seeds (ten packings and
# twenty runs, one thread each, two at a time on two cores). The same folder also gives the
# belt-box table of docs/rolling.md (bench/ab/belt_psi.sh prints it from N = 5).
#
#   bench/ab/seeds.sh                        # about 30 CPU-minutes
#   LOADING=3 STEADY=0.4 bench/ab/seeds.sh   # what docs/accuracy.md quotes: 3 s of loading,
#                                            # the window from 1.2 s on (about 20 CPU-min)
#   SEEDS="1 3" bench/ab/seeds.sh            # the first three seeds only
#
# WORK (default build/bench-ab-seeds) is kept: running the script again continues where it
# stopped, and a finished one just prints again. LOADING (s) shortens the loading stage,
# STEADY sets granite ab's --steady-from (the share of the stage before the window).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${GRANITE:-$root/build/granite}
seeds=${SEEDS:-1 3 5 10}
work=${WORK:-$root/build/bench-ab-seeds}
scene=$root/studies/belt_vortex/scenarios/belt_vortex.cfg
extra=()
if [ -n "${LOADING:-}" ]; then extra+=(--set "stages.loading.duration=$LOADING"); fi
if [ -n "${STEADY:-}" ]; then extra+=(--steady-from "$STEADY"); fi
mkdir -p "$work"
for n in $seeds; do
    echo "bench/ab/seeds.sh: $n seed(s) in $work/ab" >&2
    "$granite" ab "$scene" psi0:contact.rolling.mu_r=0 psi20:contact.rolling.mu_r=0.364 \
        --preset fast --seeds "$n" -o "$work/ab" "${extra[@]}" \
        --observe particles,sigma_n,ratios,floor_share,flow > /dev/null
    cp "$work/ab/ab.csv" "$work/ab-$n.csv"
    cp "$work/ab/ab.md" "$work/ab-$n.md"
    cp "$work/ab/ab.png" "$work/ab-$n.png"
done
cp "$work/ab/cost.csv" "$work/cost.csv"
python3 "$here/seeds_summary.py" "$work" $seeds
