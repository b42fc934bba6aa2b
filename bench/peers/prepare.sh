#!/usr/bin/env bash
# Build bench/peers/packing.csv.gz, the one packing that granite, LIGGGHTS and LAMMPS all
# start from (run.sh only unpacks it; run this again only to change the scene).
#
#   bench/peers/prepare.sh [GRANITE_BINARY]
#
# 1. granite's packing stage of studies/belt_vortex/scenarios/belt_vortex.cfg (fast preset E = 1e7 Pa, ~12 min on
#    2 busy cores; cached in GRANITE_CACHE_DIR afterwards), loading stage cut to 0 s;
# 2. the last particles_*.vtp -> CSV (make_packing.py);
# 3. re-settled at E = 1e8, 1e9 and 1e10 Pa in turn (relax.cfg; each for at most 0.3, 0.3
#    and 0.15 s, ending earlier once the kinetic energy per grain is below 2e-9 J, after
#    0.01 s at least). Without this the 10 GPa
#    benchmark would start from overlaps made for 10 MPa and time an explosion (~6 m/s
#    after 1 ms). Each step resets the velocities and drops the friction history, which is
#    harmless: only the rest state is kept.
# Environment: PACK_VTU=FILE skips step 1 and starts from that VTU (or a CSV x,y,r);
# SCHEDULE="E:seconds ..." (default "1e8:0.3 1e9:0.3 1e10:0.15"); WORK=DIR (default a
# temporary folder); THREADS (default 2). About 10-20 min on 2 busy cores after the packing.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${1:-${GRANITE:-$root/build/granite}}
threads=${THREADS:-2}
work=${WORK:-$(mktemp -d /tmp/granite-peers-prepare.XXXXXX)}
mkdir -p "$work"
[ -x "$granite" ] || { echo "prepare.sh: no granite binary at $granite (build first)" >&2; exit 2; }

if [ -z "${PACK_VTU:-}" ]; then
    "$granite" run "$root/studies/belt_vortex/scenarios/belt_vortex.cfg" --preset fast --set 'stages.[1].duration=0.0' \
        --set output.figures=false --set output.vtk_format=ascii --threads "$threads" \
        --overwrite -o "$work/pack"
    PACK_VTU=$(ls "$work"/pack/particles_*.vtp | sort | tail -1)
fi
echo "prepare.sh: packing from $PACK_VTU"
case $PACK_VTU in *.vtp | *.vtu) python3 "$here/make_packing.py" --stats "$PACK_VTU" ;; esac
python3 "$here/make_packing.py" --csv-only "$PACK_VTU" "$work/start" >/dev/null
prev=$work/start/packing.csv
for step in ${SCHEDULE:-1e8:0.3 1e9:0.3 1e10:0.15}; do
    e=${step%%:*}
    "$granite" run "$here/relax.cfg" --threads "$threads" --set "particles.[0].path=$prev" \
        --set output.vtk_format=ascii \
        --set "materials.[0].E=$e" --set "stages.[0].duration=${step#*:}" --overwrite -o "$work/relax_$e" \
        > "$work/relax_$e.log" 2>&1 || { tail -5 "$work/relax_$e.log" >&2; exit 1; }
    grep '^granite: done' "$work/relax_$e.log" || true
    vtu=$(ls "$work"/relax_$e/particles_*.vtp | sort | tail -1)
    echo -n "prepare.sh: E = $e: "
    python3 "$here/make_packing.py" --stats "$vtu"
    python3 "$here/make_packing.py" --csv-only "$vtu" "$work/e_$e" >/dev/null
    prev=$work/e_$e/packing.csv
done
gzip -9 -n -c "$prev" > "$here/packing.csv.gz"
echo "prepare.sh: wrote $here/packing.csv.gz ($(($(wc -l < "$prev") - 1)) particles)"
