#!/usr/bin/env bash
# granite throughput against the number of particles and of threads (docs/performance.md,
# "Scaling with N and threads"): the peer benchmark's scene (bench/peers/granite_belt.cfg,
# E = 10 GPa, dt = 1e-6 s, output off), its packing tiled side by side in wider boxes:
#   half a box (~10k), 2 boxes (~43k), 8 (~170k) and 32 (~680k particles),
# so every size has the same settled contact network per particle.
#
#   bench/scaling/run.sh                 # ~5 min on 2 cores
#   SIZES="half 2" THREADS="1 2" RUNS=3 WORK_PS=1e8 bench/scaling/run.sh
#
# Steps per run: WORK_PS (1e8) / N particle-steps (at least MIN_STEPS, 20), so every run does the
# same work. Per (size, threads): one 0-step run (reading the packing, first neighbour list)
# whose times are subtracted, then RUNS timed runs; sizes and thread counts are interleaved
# in each round. Prints medians: particle-steps/s by wall time (what threads should raise)
# and by CPU time (user+sys; flat if the work per particle does not grow with N), and the
# cost per particle-step in ns.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
peers=$root/bench/peers
granite=${GRANITE:-$root/build/granite}
sizes=${SIZES:-half 2 8 32}
thread_list=${THREADS:-1 2}
runs=${RUNS:-3}
work_ps=${WORK_PS:-1e8}
min_steps=${MIN_STEPS:-20}
work=${WORK:-$(mktemp -d /tmp/granite-scaling.XXXXXX)}
TIME=/usr/bin/time
mkdir -p "$work"
[ -x "$granite" ] || { echo "scaling/run.sh: no granite at $granite (build first or set GRANITE)" >&2; exit 1; }
[ -x "$TIME" ] || { echo "scaling/run.sh: no GNU time (bench/peers/install.sh)" >&2; exit 1; }

gzip -dc "$peers/packing.csv.gz" > "$work/base.csv"
for s in $sizes; do
    if [ "$s" = half ]; then opt=(--half); else opt=(--tiles "$s"); fi
    python3 "$peers/make_packing.py" --csv-only "${opt[@]}" "$work/base.csv" "$work/n_$s" >/dev/null
done

# run_one SIZE THREADS STEPS TAG
run_one() {
    local s=$1 t=$2 st=$3 tag=$4 dir=$work/n_$1 N XLO XHI
    N=$(. "$dir/packing.env"; echo "$N")
    XLO=$(. "$dir/packing.env"; echo "$XLO")
    XHI=$(. "$dir/packing.env"; echo "$XHI")
    local dur
    dur=$(python3 -c "print(repr($st * 1e-6))")
    if ! "$TIME" -f '%e %U %S %M' -o "$work/time.txt" "$granite" run "$peers/granite_belt.cfg" \
        --quiet --threads "$t" --set "particles.[0].path=$dir/packing.csv" \
        --set "stages.[0].duration=$dur" --set "walls.AB.point=[$XLO,0.0]" \
        --set "walls.CD.point=[$XHI,0.0]" -o "$work/out" > "$work/log.txt" 2>&1; then
        tail -5 "$work/log.txt" >&2
        echo "scaling/run.sh: granite failed (size $s, threads $t)" >&2
        exit 1
    fi
    read -r wall user sys rss < <(tail -1 "$work/time.txt")
    echo "$s $N $t $tag $st $wall $user $sys $rss" >> "$work/results.txt"
    printf '  N %7d  threads %d  %-6s %6d steps  wall %7.2f s  cpu %7.2f s  RSS %7.1f MiB\n' \
        "$N" "$t" "$tag" "$st" "$wall" "$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')" \
        "$(awk -v k="$rss" 'BEGIN { print k / 1024 }')"
}

steps_for() {
    local N
    N=$(. "$work/n_$1/packing.env"; echo "$N")
    awk -v w="$work_ps" -v n="$N" -v m="$min_steps" 'BEGIN { s = int(w / n + 0.5); print (s < m ? m : s) }'
}

: > "$work/results.txt"
echo "scaling/run.sh: sizes '$sizes', threads '$thread_list', $runs rounds, $work_ps particle-steps a run; work $work"
echo "scaling/run.sh: load before: $(uptime | sed 's/.*load average/load average/')"
for s in $sizes; do
    for t in $thread_list; do run_one "$s" "$t" 0 setup; done
done
for r in $(seq 1 "$runs"); do
    for s in $sizes; do
        for t in $thread_list; do run_one "$s" "$t" "$(steps_for "$s")" "run$r"; done
    done
done
echo "scaling/run.sh: load after: $(uptime | sed 's/.*load average/load average/')"
python3 "$here/summary.py" "$work/results.txt"
