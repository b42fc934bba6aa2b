#!/usr/bin/env bash
# granite against LIGGGHTS and LAMMPS on the paper's scene (docs/performance.md, "Against
# LIGGGHTS and LAMMPS"): the belt stage at E = 10 GPa, dt = 1e-6 s, from one fixed packing
# (packing.csv.gz, made by prepare.sh), one core each, output off. SCENE=3d runs the 3D
# scene instead: the settled column of 23 000 spheres of packing3d.csv.gz (prepare3d.sh) on
# a belt floor, E = 1e7 Pa, dt = 1e-5 s (granite_column.cfg, in3d.liggghts, in3d.lammps).
#
#   bench/peers/run.sh            # 3 interleaved rounds of 10 000 steps (~5 min on 2 cores)
#   RUNS=5 STEPS=2000 bench/peers/run.sh
#   SCENE=3d RUNS=5 bench/peers/run.sh     # 5 rounds of 5000 steps of the 3D column
#
# Environment: GRANITE (default build/granite), RUNS (3), STEPS (10000; 5000 in 3D), CODES
# ("granite liggghts lammps"), THREADS (granite's --threads, 1), WORK (a temporary folder,
# kept), GRANITE_BASE: a second granite binary (an older commit's build) run as code "base"
# in the same rounds, so a change is judged against its baseline interleaved, with the
# ratios of both to the peers and granite/base,
# CHECK=1: one more, untimed granite run that writes its end state, and check.py compares
# the kinetic energies of the three codes after STEPS (a physics cross-check, not a test).
# GRANITE_ARGS: more arguments for both granite codes (e.g. "--set neighbor.skin=0.3");
# LIGGGHTS_SKIN, LAMMPS_SKIN: the peers' neighbour skin in m (default the decks', 1.2 mm);
# TILES (3D): the column tiled TILES times along x (make_packing3d.py --tiles), CUT (3D):
# only its lowest fraction CUT (--cut), for scenes of other sizes from the same network.
# PIN=C: every code runs on CPU C (taskset). This VM's two vCPUs differ in speed by up to
# 1.4x from hour to hour (docs/performance.md), and unpinned a code lands on either, so a
# ratio can be one CPU's speed against the other's; pinned, all codes see the same CPU.
# On a busy machine the wall time is mostly waiting for a core: then read the "cpu" columns
# (user + sys, minus the 0-step run's), which a waiting process does not accumulate.
# Each round runs every code once, in turn, so load that comes and goes hits all of them.
# Per run: wall, user and sys seconds and peak RSS (GNU time). Also, once per code: the same scene
# with 0 steps (set-up: reading, first neighbour list and forces), subtracted from the wall
# time for the "loop" rate, and a one-grain run whose peak RSS is the code's fixed memory,
# subtracted before dividing by N for the memory per particle.
# Needs bench/peers/install.sh (lammps, liggghts, GNU time) and python3.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
granite=${GRANITE:-$root/build/granite}
runs=${RUNS:-3}
scene=${SCENE:-2d}
case $scene in
2d) steps=${STEPS:-10000} dt=1e-6 cfg=granite_belt.cfg lig=in.liggghts lmpin=in.lammps ;;
3d) steps=${STEPS:-5000} dt=1e-5 cfg=granite_column.cfg lig=in3d.liggghts lmpin=in3d.lammps ;;
*) echo "run.sh: SCENE must be 2d or 3d (got '$scene')" >&2; exit 1 ;;
esac
read -r -a gargs <<< "${GRANITE_ARGS:-}"
[ -z "${LIGGGHTS_SKIN:-}" ] || lskin=(-var skin "$LIGGGHTS_SKIN")
[ -z "${LAMMPS_SKIN:-}" ] || mskin=(-var skin "$LAMMPS_SKIN")
codes=${CODES:-granite liggghts lammps}
base=${GRANITE_BASE:-}
# added once: CODES="granite base" with GRANITE_BASE ran base twice a round
case " $codes " in *" base "*) ;; *) [ -z "$base" ] || codes="$codes base" ;; esac
threads=${THREADS:-1}
work=${WORK:-$(mktemp -d /tmp/granite-peers.XXXXXX)}
mkdir -p "$work"
export OMP_NUM_THREADS=1
TIME=/usr/bin/time

die() { echo "run.sh: $*" >&2; exit 1; }
[ -x "$TIME" ] || die "no GNU time at $TIME (bench/peers/install.sh)"
for c in $codes; do
    case $c in
    granite) [ -x "$granite" ] || die "no granite binary at $granite (build first or set GRANITE)" ;;
    base) [ -x "$base" ] || die "no granite binary at GRANITE_BASE=$base" ;;
    liggghts) command -v liggghts >/dev/null || die "no liggghts (bench/peers/install.sh)" ;;
    lammps) command -v lmp >/dev/null || die "no lmp (bench/peers/install.sh)" ;;
    *) die "unknown code '$c' in CODES" ;;
    esac
done

# The scene: the committed packing, and a one-grain scene for the memory baseline.
if [ "$scene" = 2d ]; then
    gzip -dc "$here/packing.csv.gz" > "$work/packing.csv"
    python3 "$here/make_packing.py" "$work/packing.csv" "$work/scene" >/dev/null
    printf 'x,y,r\n0.0,0.003,0.003\n' > "$work/one.csv"
    python3 "$here/make_packing.py" "$work/one.csv" "$work/one" >/dev/null
else
    gzip -dc "$here/packing3d.csv.gz" > "$work/packing.csv"
    python3 "$here/make_packing3d.py" "$work/packing.csv" "$work/scene" --tiles "${TILES:-1}" \
        --cut "${CUT:-1}" >/dev/null
    printf 'x,y,z,r\n0.0,0.0,0.003,0.003\n' > "$work/one.csv"
    python3 "$here/make_packing3d.py" "$work/one.csv" "$work/one" >/dev/null
fi
. "$work/scene/packing.env"
n=$N

# run_one CODE SCENE_DIR STEPS TAG: one timed run; appends "code tag steps wall user sys rss_kb"
run_one() {
    local code=$1 dir=$2 s=$3 tag=$4 log=$work/$1_$4.log
    local xlo xhi
    xlo=$(. "$dir/packing.env"; echo "$XLO")
    xhi=$(. "$dir/packing.env"; echo "$XHI")
    local dur
    dur=$(python3 -c "print(repr($s * $dt))")
    local bin=$granite walls
    [ "$code" != base ] || bin=$base
    if [ "$scene" = 2d ]; then
        walls=(--set "walls.AB.point=[$xlo,0.0]" --set "walls.CD.point=[$xhi,0.0]")
    else
        walls=(--set "walls.left.point=[$xlo,0.0,0.0]" --set "walls.right.point=[$xhi,0.0,0.0]")
    fi
    case $code in
    granite | base)
        cmd=("$bin" run "$here/$cfg" --quiet --threads "$threads"
             --set "particles.[0].path=$dir/packing.csv" --set "stages.[0].duration=$dur"
             "${walls[@]}" ${gargs[@]+"${gargs[@]}"} -o "$work/out_granite") ;;
    liggghts)
        cmd=(liggghts -nocite -log none -in "$here/$lig" -var data "$dir/data.liggghts"
             -var steps "$s" -var xlo "$xlo" -var xhi "$xhi" ${lskin[@]+"${lskin[@]}"}) ;;
    lammps)
        cmd=(lmp -nocite -log none -in "$here/$lmpin" -var data "$dir/data.lammps"
             -var steps "$s" -var xlo "$xlo" -var xhi "$xhi" ${mskin[@]+"${mskin[@]}"}) ;;
    esac
    # a used folder is refused (granite run --overwrite); removed here, untimed, so an
    # older build (GRANITE_BASE) that lacks the option runs the same command
    rm -rf "$work/out_granite"
    [ -z "${PIN:-}" ] || cmd=(taskset -c "$PIN" "${cmd[@]}")
    if ! (cd "$work" && "$TIME" -f '%e %U %S %M' -o "$work/time.txt" "${cmd[@]}" > "$log" 2>&1); then
        tail -5 "$log" >&2
        die "$code ($tag) failed; log: $log"
    fi
    if [ "$code" != granite ] && [ "$code" != base ] && ! grep -aq '^Loop time' "$log"; then
        die "$code ($tag) ran no loop; log: $log"
    fi
    read -r wall user sys rss < <(tail -1 "$work/time.txt")
    echo "$code $tag $s $wall $user $sys $rss" >> "$work/results.txt"
    printf '  %-9s %-6s %6d steps  wall %7.2f s  user %7.2f s  sys %5.2f s  peak RSS %7.1f MiB\n' \
        "$code" "$tag" "$s" "$wall" "$user" "$sys" "$(awk -v k="$rss" 'BEGIN { print k / 1024 }')"
}

: > "$work/results.txt"
echo "run.sh: $scene scene, N = $n particles, $steps steps, $runs rounds, granite --threads $threads, pinned to CPU ${PIN:-none}; work $work"
[ -z "${GRANITE_ARGS:-}${LIGGGHTS_SKIN:-}${LAMMPS_SKIN:-}" ] ||
    echo "run.sh: GRANITE_ARGS='${GRANITE_ARGS:-}' LIGGGHTS_SKIN=${LIGGGHTS_SKIN:-deck} LAMMPS_SKIN=${LAMMPS_SKIN:-deck}"
echo "run.sh: load before: $(uptime | sed 's/.*load average/load average/')"
echo "run.sh: $(lmp -h 2>/dev/null | grep -m1 'Large-scale' | sed 's/ *$//' || true)"
echo "run.sh: $({ liggghts -log none -h 2>/dev/null || true; } | grep -m1 'Version' || true)"
echo "run.sh: granite $("$granite" --version 2>/dev/null || echo '?')"
[ -z "$base" ] || echo "run.sh: base $base: $("$base" --version 2>/dev/null || echo '?')"
for c in $codes; do
    run_one "$c" "$work/one" 0 one
    run_one "$c" "$work/scene" 0 setup
done
for r in $(seq 1 "$runs"); do
    for c in $codes; do
        run_one "$c" "$work/scene" "$steps" "run$r"
    done
done
echo "run.sh: load after: $(uptime | sed 's/.*load average/load average/')"
python3 "$here/summary.py" "$work/results.txt" "$n"
if [ "${CHECK:-0}" = 1 ] && [ "$codes" = "granite liggghts lammps" ]; then
    dur=$(python3 -c "print(repr($steps * $dt))")
    "$granite" run "$here/$cfg" --quiet --threads "$threads" ${gargs[@]+"${gargs[@]}"} \
        --set "particles.[0].path=$work/scene/packing.csv" --set "stages.[0].duration=$dur" \
        --set output.vtk=true --set output.vtk_format=ascii --overwrite -o "$work/out_check" \
        > "$work/granite_check.log" 2>&1 ||
        die "granite check run failed; log: $work/granite_check.log"
    python3 "$here/check.py" "$steps" "$(ls "$work"/out_check/particles_*.vtp | sort | tail -1)" \
        "$work/liggghts_run$runs.log" "$work/lammps_run$runs.log"
fi
