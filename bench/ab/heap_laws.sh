#!/usr/bin/env bash
# The rolling laws side by side on the demo heap (docs/rolling.md, "Comparing laws: granite
# ab"): scenarios/pile_rolling.cfg (2D, 400 grains) with model A at mu_r = 0, 0.2 (the
# file's) and 0.5, no rolling law, model B (viscous, 1 s/m: stable under the impacts of the
# collapse) and model C at mu_r = 0.2, five paired seeds; prints the comparison's table.
#
#   bench/ab/heap_laws.sh            # about 20 CPU-seconds
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${GRANITE:-$root/build/granite}
work=${WORK:-$root/build/bench-ab-laws}
"$granite" ab "$root/scenarios/pile_rolling.cfg" A0:contact.rolling.mu_r=0 A02 \
    A05:contact.rolling.mu_r=0.5 none:contact.rolling.law=none \
    B:contact.rolling.law=b B:contact.rolling.mu_r=1 C:contact.rolling.law=c \
    --seeds "${SEEDS:-5}" -o "$work" -q
