#!/usr/bin/env bash
# granite throughput against the number of particles and of threads (docs/performance.md,
# "Scaling with N and threads"): the peer benchmark's scene (bench/peers/granite_belt.cfg,
# E = 10 GPa, dt = 1e-6 s, output off), its packing tiled side by side in wider boxes:
#   half a box (~10k), 2 boxes (~43k), 8 (~170k) and 32 (~680k particles),
# so every size starts from the same settled contact network per particle.
#
#   bench/scaling/run.sh                 # ~6-10 min on 2 cores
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
#
# The two vCPUs of the machine this was written on are not alike, and which is faster
# changes from hour to hour (docs/performance.md, "Two threads"). A one-thread run left to
# the scheduler lands on either, so its sizes could be measured on different cores and its
# rate against two threads depends on where it ran. With PIN=1 (the default where taskset
# exists and the process may use two or more CPUs) every one-thread run is made once on
# each CPU, pinned, in every round: the cost against N is compared on one core at a time,
# and two threads (left to the scheduler on all of them) against the faster core's rate,
# with the ceiling that the slower core leaves printed beside it. PIN=0: unpinned, as before;
# CPUS="0 1": the CPUs to pin to (default: every CPU this process may use).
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

cpus=${CPUS:-$(python3 -c "import os; print(' '.join(map(str, sorted(os.sched_getaffinity(0)))))")}
pin=${PIN:-}
if [ -z "$pin" ]; then
    if command -v taskset > /dev/null && [ "$(echo $cpus | wc -w)" -ge 2 ]; then pin=1; else pin=0; fi
fi
if [ "$pin" = 1 ] && ! command -v taskset > /dev/null; then
    echo "scaling/run.sh: PIN=1 needs taskset (util-linux)" >&2; exit 1
fi

# run_one SIZE THREADS TAG [CPU]: REPS runs of STEPS steps, their stepping times summed;
# with CPU, pinned to it
run_one() {
    local s=$1 t=$2 tag=$3 core=${4:--} dir=$work/n_$1 N XLO XHI reps
    local -a launch=()
    [ "$core" = - ] || launch=(taskset -c "$core")
    N=$(. "$dir/packing.env"; echo "$N")
    XLO=$(. "$dir/packing.env"; echo "$XLO")
    XHI=$(. "$dir/packing.env"; echo "$XHI")
    reps=$(awk -v w="$work_ps" -v n="$N" -v s="$steps" 'BEGIN { r = int(w / (n * s) + 0.5); print (r < 1 ? 1 : r) }')
    local dur wall=0 cpu=0 ps=0 rss=0 contacts=0 w c
    dur=$(python3 -c "print(repr($steps * 1e-6))")
    for _ in $(seq 1 "$reps"); do
        rm -rf "$work/out"   # a used folder is refused (granite run --overwrite); untimed
        if ! "$TIME" -f '%M' -o "$work/time.txt" "${launch[@]}" "$granite" run "$peers/granite_belt.cfg" \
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
    echo "$s $N $t $tag $steps $reps $wall $cpu $ps $rss $contacts $core" >> "$work/results.txt"
    printf '  N %7d  threads %d  cpu %-3s %-5s %2d x %d steps  loop wall %7.2f s  cpu %7.2f s  %5.2f contacts/grain  RSS %7.1f MiB\n' \
        "$N" "$t" "$core" "$tag" "$reps" "$steps" "$wall" "$cpu" \
        "$(awk -v c="$contacts" -v n="$N" 'BEGIN { print c / n }')" "$(awk -v k="$rss" 'BEGIN { print k / 1024 }')"
}

: > "$work/results.txt"
echo "scaling/run.sh: sizes '$sizes', threads '$thread_list', $runs rounds, $steps steps a run, $work_ps particle-steps a sample; one thread pinned to each of CPUs '$cpus': $([ "$pin" = 1 ] && echo yes || echo no); work $work"
echo "scaling/run.sh: load before: $(uptime | sed 's/.*load average/load average/')"
for r in $(seq 1 "$runs"); do
    for s in $sizes; do
        for t in $thread_list; do
            if [ "$t" = 1 ] && [ "$pin" = 1 ]; then
                for c in $cpus; do run_one "$s" 1 "run$r" "$c"; done
            else
                run_one "$s" "$t" "run$r"
            fi
        done
    done
done
echo "scaling/run.sh: load after: $(uptime | sed 's/.*load average/load average/')"
python3 "$here/summary.py" "$work/results.txt"
