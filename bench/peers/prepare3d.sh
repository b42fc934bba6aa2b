#!/usr/bin/env bash
# Build bench/peers/packing3d.csv.gz, the one 3D packing that granite, LIGGGHTS and LAMMPS
# all start from in run.sh SCENE=3d (run.sh only unpacks it; run this again only to change
# the scene).
#
#   bench/peers/prepare3d.sh [GRANITE_BINARY]
#
# 1. column3d_pack.cfg: 23 000 spheres, r uniform in [2, 3] mm, a loose random fill of a
#    0.1 x 0.1 x 0.55 m box, settled under gravity at E = 1e7 Pa with still walls until the
#    kinetic energy per grain is below 1e-9 J (after 0.6 s at least; about 0.6 s, 17 600
#    steps, 2 min of CPU on 2 threads);
# 2. its last particles_*.vtp -> x,y,z,r (make_packing3d.py), gzipped.
# The benchmark runs the same laws at E = 1e7 Pa, so no re-settling is needed (the 2D
# scene's prepare.sh re-settles at 10 GPa). Environment: WORK=DIR (default a temporary
# folder); THREADS (default 2).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${1:-${GRANITE:-$root/build/granite}}
threads=${THREADS:-2}
work=${WORK:-$(mktemp -d /tmp/granite-peers-prepare3d.XXXXXX)}
mkdir -p "$work"
[ -x "$granite" ] || { echo "prepare3d.sh: no granite binary at $granite (build first)" >&2; exit 2; }
"$granite" run "$here/column3d_pack.cfg" --threads "$threads" -o "$work/pack" \
    --set output.vtk_format=ascii \
    > "$work/pack.log" 2>&1 || { tail -5 "$work/pack.log" >&2; exit 1; }
grep '^granite: done' "$work/pack.log" || true
vtu=$(ls "$work"/pack/particles_*.vtp | sort | tail -1)
echo -n "prepare3d.sh: "
python3 "$here/make_packing3d.py" --stats "$vtu"
python3 "$here/make_packing3d.py" --csv-only "$vtu" "$work/out" >/dev/null
gzip -9 -n -c "$work/out/packing.csv" > "$here/packing3d.csv.gz"
echo "prepare3d.sh: wrote $here/packing3d.csv.gz ($(($(wc -l < "$work/out/packing.csv") - 1)) spheres)"
