#!/usr/bin/env bash
# granite throughput against the number of particles and of threads (docs/performance.md,
# "Scaling with N and threads"): the peer benchmark's scene (bench/peers/granite_belt.cfg,
# E = 10 GPa, dt = 1e-6 s, output off), its packing tiled side by side in wider boxes:
#   half a box (~10k), 2 boxes (~43k), 8 (~170k) and 32 (~680k particles),
# so every size starts from the same settled contact network per particle.
#
#   bench/scaling/run.sh                 # ~6 min on 2 cores
#   SIZES="half 2" THREADS="1 2" RUNS=3 WORK_PS=2e7 bench/scaling/run.sh
#
# Every run takes STEPS (300) steps from the packing, so every size simulates the same
# 0.3 ms of the same state: the contacts per grain stay alike (printed). (Running the small
# sizes for more steps instead lets their grains shear and loosen under the belts, which
# makes their particle-steps cheaper.) A size is run REPS = WORK_PS (1e8) / (N x STEPS)
# times in a row (at least once) and the stepping loops' own wall and CPU times are summed,
# as granite reports them ("stepping took ..."), so reading the packing is not timed. Sizes
# and thread counts are interleaved in each of RUNS (3) rounds; the summary prints medians:
# particle-steps/s by wall time (what threads should raise), by CPU time, and the cost per
# particle-step in ns.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
peers=$root/bench/peers
granite=${GRANITE:-$root/build/granite}
sizes=${SIZES:-half 2 8 32}
thread_list=${THREADS:-1 2}
runs=${RUNS:-3}
work_ps=${WORK_PS:-1e8}
steps=${STEPS:-300}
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

# run_one SIZE THREADS TAG: REPS runs of STEPS steps, their stepping times summed
run_one() {
    local s=$1 t=$2 tag=$3 dir=$work/n_$1 N XLO XHI reps
    N=$(. "$dir/packing.env"; echo "$N")
    XLO=$(. "$dir/packing.env"; echo "$XLO")
    XHI=$(. "$dir/packing.env"; echo "$XHI")
    reps=$(awk -v w="$work_ps" -v n="$N" -v s="$steps" 'BEGIN { r = int(w / (n * s) + 0.5); print (r < 1 ? 1 : r) }')
    local dur wall=0 cpu=0 ps=0 rss=0 contacts=0
    dur=$(python3 -c "print(repr($steps * 1e-6))")
    for _ in $(seq 1 "$reps"); do
        if ! "$TIME" -f '%M' -o "$work/time.txt" "$granite" run "$peers/granite_belt.cfg" \
            --threads "$t" --set "particles.[0].path=$dir/packing.csv" \
            --set "stages.[0].duration=$dur" --set "walls.AB.point=[$XLO,0.0]" \
            --set "walls.CD.point=[$XHI,0.0]" -o "$work/out" > "$work/log.txt" 2>&1; then
            tail -5 "$work/log.txt" >&2
            echo "scaling/run.sh: granite failed (size $s, threads $t)" >&2
            exit 1
        fi
        read -r w c < <(sed -n 's/.*stepping took \([0-9.]*\) s (\([0-9.]*\) s CPU).*/\1 \2/p' "$work/log.txt")
        [ -n "${w:-}" ] || { echo "scaling/run.sh: no 'stepping took' line in the log" >&2; exit 1; }
        contacts=$(grep -o '[0-9]* contacts' "$work/log.txt" | tail -1 | cut -d' ' -f1)
        wall=$(awk -v a="$wall" -v b="$w" 'BEGIN { print a + b }')
        cpu=$(awk -v a="$cpu" -v b="$c" 'BEGIN { print a + b }')
        ps=$(awk -v a="$ps" -v n="$N" -v s="$steps" 'BEGIN { print a + n * s }')
        rss=$(awk -v a="$rss" -v b="$(tail -1 "$work/time.txt")" 'BEGIN { print (b > a ? b : a) }')
    done
    echo "$s $N $t $tag $steps $reps $wall $cpu $ps $rss $contacts" >> "$work/results.txt"
    printf '  N %7d  threads %d  %-5s %2d x %d steps  loop wall %7.2f s  cpu %7.2f s  %5.2f contacts/grain  RSS %7.1f MiB\n' \
        "$N" "$t" "$tag" "$reps" "$steps" "$wall" "$cpu" \
        "$(awk -v c="$contacts" -v n="$N" 'BEGIN { print c / n }')" "$(awk -v k="$rss" 'BEGIN { print k / 1024 }')"
}

: > "$work/results.txt"
echo "scaling/run.sh: sizes '$sizes', threads '$thread_list', $runs rounds, $steps steps a run, $work_ps particle-steps a sample; work $work"
echo "scaling/run.sh: load before: $(uptime | sed 's/.*load average/load average/')"
for r in $(seq 1 "$runs"); do
    for s in $sizes; do
        for t in $thread_list; do run_one "$s" "$t" "run$r"; done
    done
done
echo "scaling/run.sh: load after: $(uptime | sed 's/.*load average/load average/')"

# The cores of a shared VM need not be alike (docs/performance.md, "Two threads"): one
# thread pinned to each core in turn on the smallest size, so that the two-thread speedup
# can be read against what each core does alone at the time of the run.
if command -v taskset > /dev/null && [ "${CORE_PROBE:-1}" = 1 ]; then
    first=${sizes%% *}
    dir=$work/n_$first
    N=$(. "$dir/packing.env"; echo "$N")
    XLO=$(. "$dir/packing.env"; echo "$XLO")
    XHI=$(. "$dir/packing.env"; echo "$XHI")
    dur=$(python3 -c "print(repr($steps * 1e-6))")
    line="scaling/run.sh: one thread pinned to each core, N $N, CPU ns per particle-step (median of 3):"
    cpus=$(python3 -c "import os; print(' '.join(map(str, sorted(os.sched_getaffinity(0)))))")
    for c in $cpus; do
        vals=""
        for _ in 1 2 3; do
            taskset -c "$c" "$granite" run "$peers/granite_belt.cfg" --threads 1 \
                --set "particles.[0].path=$dir/packing.csv" --set "stages.[0].duration=$dur" \
                --set "walls.AB.point=[$XLO,0.0]" --set "walls.CD.point=[$XHI,0.0]" \
                -o "$work/out" > "$work/log.txt" 2>&1 || continue
            cpu=$(sed -n 's/.*stepping took [0-9.]* s (\([0-9.]*\) s CPU).*/\1/p' "$work/log.txt")
            vals="$vals $(awk -v c="$cpu" -v n="$N" -v s="$steps" 'BEGIN { printf "%.1f", c * 1e9 / (n * s) }')"
        done
        line="$line  cpu$c $(echo $vals | tr ' ' '\n' | sort -n | sed -n 2p)"
    done
    echo "$line"
fi
python3 "$here/summary.py" "$work/results.txt"
