#!/usr/bin/env bash
# Build bench/peers/packing.csv.gz, the one packing that granite, LIGGGHTS and LAMMPS all
# start from (run.sh only unpacks it; run this again only to change the scene).
#
#   bench/peers/prepare.sh [GRANITE_BINARY]
#
# 1. granite's packing stage of scenarios/belt_vortex.cfg (fast preset E = 1e7 Pa, ~12 min on
#    2 busy cores; cached in GRANITE_CACHE_DIR afterwards), loading stage cut to 0 s;
# 2. the last particles_*.vtu -> CSV (make_packing.py);
# 3. re-settled at E = 1e8, 1e9 and 1e10 Pa in turn (relax.cfg, each stage ends when the
#    kinetic energy per grain is below 2e-9 J, at least 0.03 s). Without this the 10 GPa
#    benchmark would start from overlaps made for 10 MPa and time an explosion (~6 m/s
#    after 1 ms). Each step resets the velocities and drops the friction history, which is
#    harmless: only the rest state is kept.
# Environment: PACK_VTU=FILE skips step 1 and starts from that VTU; WORK=DIR (default a
# temporary folder); THREADS (default 2).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${1:-${GRANITE:-$root/build/granite}}
threads=${THREADS:-2}
work=${WORK:-$(mktemp -d /tmp/granite-peers-prepare.XXXXXX)}
mkdir -p "$work"
[ -x "$granite" ] || { echo "prepare.sh: no granite binary at $granite (build first)" >&2; exit 2; }

if [ -z "${PACK_VTU:-}" ]; then
    "$granite" run "$root/scenarios/belt_vortex.cfg" --set 'stages.[1].duration=0.0' \
        --set output.figures=false --threads "$threads" -o "$work/pack"
    PACK_VTU=$(ls "$work"/pack/particles_*.vtu | sort | tail -1)
fi
echo "prepare.sh: packing from $PACK_VTU"
python3 "$here/make_packing.py" --stats "$PACK_VTU" -
python3 "$here/make_packing.py" --csv-only "$PACK_VTU" "$work/e7" >/dev/null
prev=$work/e7/packing.csv
for e in 1e8 1e9 1e10; do
    "$granite" run "$here/relax.cfg" --quiet --threads "$threads" \
        --set "particles.[0].path=$prev" --set "materials.[0].E=$e" -o "$work/relax_$e"
    vtu=$(ls "$work"/relax_$e/particles_*.vtu | sort | tail -1)
    echo -n "prepare.sh: E = $e: "
    python3 "$here/make_packing.py" --stats "$vtu" -
    python3 "$here/make_packing.py" --csv-only "$vtu" "$work/e_$e" >/dev/null
    prev=$work/e_$e/packing.csv
done
gzip -9 -n -c "$prev" > "$here/packing.csv.gz"
echo "prepare.sh: wrote $here/packing.csv.gz ($(($(wc -l < "$prev") - 1)) particles)"
