#!/usr/bin/env bash
# Rolling model A on the demo heap (docs/rolling.md, "Comparing laws: granite ab"):
# scenarios/pile_rolling.cfg (2D, 400 grains poured onto a rough floor) with mu_r = 0
# against mu_r = 0.364 (psi = 20 deg), five paired seeds; prints the comparison's table.
#
#   bench/ab/heap_mu_r.sh            # about 10 CPU-seconds
#   SEEDS=10 bench/ab/heap_mu_r.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${GRANITE:-$root/build/granite}
work=${WORK:-$root/build/bench-ab-heap}
"$granite" ab "$root/scenarios/pile_rolling.cfg" mu0:contact.rolling.mu_r=0 \
    mu364:contact.rolling.mu_r=0.364 --seeds "${SEEDS:-5}" -o "$work" -q
