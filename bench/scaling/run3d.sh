#!/usr/bin/env bash
# granite's 3D cost per particle-step and memory per grain against N (docs/performance.md,
# "3D: cost against N"): the 3D peer column (bench/peers/granite_column.cfg: Hertz, Tsuji,
# Coulomb/Mindlin, rolling "a", E = 1e7 Pa, dt = 1e-5 s, belt floor, output off) from
# packing3d.csv.gz, cut to its lowest 43 % (~10k grains) or tiled side by side along x
# (make_packing3d.py --tiles: 4 -> 92k, 44 -> 1.01M), so every size starts from the same
# settled contact network. One thread.
#
#   bench/scaling/run3d.sh                          # sizes "cut0.43 4 44", ~5 min on 2 cores
#   SIZES="cut0.43 1 4" RUNS=3 bench/scaling/run3d.sh
#
# Every run takes STEPS (200) steps from the packing; a size is run REPS = WORK_PS (2e7) /
# (N x STEPS) times in a row (at least once) and the stepping loops' own CPU times are summed
# ("stepping took ..."), so reading the packing and the first build are not timed. Sizes are
# interleaved in each of RUNS (3) rounds; the summary prints medians of CPU ns per
# particle-step, each size's over the smallest's, and the peak RSS per grain after the
# one-grain run's (the fixed part) is subtracted. Unpinned: on this VM the two CPUs differ
# by up to 1.5x from hour to hour (docs/performance.md, "Scaling with N and threads").
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
peers=$root/bench/peers
granite=${GRANITE:-$root/build/granite}
sizes=${SIZES:-cut0.43 4 44}
runs=${RUNS:-3}
work_ps=${WORK_PS:-2e7}
steps=${STEPS:-200}
threads=${THREADS:-1}
work=${WORK:-$(mktemp -d /tmp/granite-scaling3d.XXXXXX)}
TIME=/usr/bin/time
mkdir -p "$work"
[ -x "$granite" ] || { echo "run3d.sh: no granite at $granite (build first or set GRANITE)" >&2; exit 1; }
[ -x "$TIME" ] || { echo "run3d.sh: no GNU time (bench/peers/install.sh)" >&2; exit 1; }

gzip -dc "$peers/packing3d.csv.gz" > "$work/base.csv"
for s in $sizes; do
    case $s in
    cut*) opt=(--cut "${s#cut}") ;;
    *) opt=(--tiles "$s") ;;
    esac
    python3 "$peers/make_packing3d.py" "$work/base.csv" "$work/n_$s" "${opt[@]}" >/dev/null
done
printf 'x,y,z,r\n0.0,0.0,0.003,0.003\n' > "$work/one.csv"
python3 "$peers/make_packing3d.py" "$work/one.csv" "$work/n_one" >/dev/null

# run_one SIZE TAG: appends "size N tag steps reps cpu_s ps rss_kB contacts"
run_one() {
    local s=$1 tag=$2 dir=$work/n_$1 N XLO XHI reps st=$steps
    N=$(. "$dir/packing.env"; echo "$N")
    XLO=$(. "$dir/packing.env"; echo "$XLO")
    XHI=$(. "$dir/packing.env"; echo "$XHI")
    [ "$s" != one ] || st=1
    reps=$(awk -v w="$work_ps" -v n="$N" -v s="$st" 'BEGIN { r = int(w / (n * s) + 0.5); print (r < 1 || n < 2 ? 1 : r) }')
    local dur cpu=0 ps=0 rss=0 contacts=0 w c
    dur=$(python3 -c "print(repr($st * 1e-5))")
    for _ in $(seq 1 "$reps"); do
        if ! "$TIME" -f '%M' -o "$work/time.txt" "$granite" run "$peers/granite_column.cfg" \
            --threads "$threads" --set "particles.[0].path=$dir/packing.csv" \
            --set "stages.[0].duration=$dur" --set "walls.left.point=[$XLO,0.0,0.0]" \
            --set "walls.right.point=[$XHI,0.0,0.0]" -o "$work/out" --overwrite > "$work/log.txt" 2>&1; then
            tail -5 "$work/log.txt" >&2
            echo "run3d.sh: granite failed (size $s)" >&2
            exit 1
        fi
        read -r w c < <(sed -n 's/.*stepping took \([0-9.]*\) s (\([0-9.]*\) s CPU).*/\1 \2/p' "$work/log.txt")
        [ -n "${c:-}" ] || { echo "run3d.sh: no 'stepping took' line in the log" >&2; exit 1; }
        contacts=$(grep -o '[0-9]* contacts' "$work/log.txt" | tail -1 | cut -d' ' -f1)
        cpu=$(awk -v a="$cpu" -v b="$c" 'BEGIN { print a + b }')
        ps=$(awk -v a="$ps" -v n="$N" -v s="$st" 'BEGIN { print a + n * s }')
        rss=$(awk -v a="$rss" -v b="$(tail -1 "$work/time.txt")" 'BEGIN { print (b > a ? b : a) }')
    done
    echo "$s $N $tag $st $reps $cpu $ps $rss ${contacts:-0}" >> "$work/results.txt"
    printf '  N %8d  %-5s %3d x %d steps  loop cpu %7.2f s  %7.1f ns/particle-step  %5.2f contacts/grain  RSS %7.1f MiB\n' \
        "$N" "$tag" "$reps" "$st" "$cpu" "$(awk -v c="$cpu" -v p="$ps" 'BEGIN { print 1e9 * c / p }')" \
        "$(awk -v c="${contacts:-0}" -v n="$N" 'BEGIN { print c / n }')" "$(awk -v k="$rss" 'BEGIN { print k / 1024 }')"
}

: > "$work/results.txt"
echo "run3d.sh: sizes '$sizes', $runs rounds, $steps steps a run, $work_ps particle-steps a sample, --threads $threads; work $work"
echo "run3d.sh: granite $("$granite" --version 2>/dev/null || echo '?')"
echo "run3d.sh: load before: $(uptime | sed 's/.*load average/load average/')"
run_one one one
for r in $(seq 1 "$runs"); do
    for s in $sizes; do
        run_one "$s" "run$r"
    done
done
echo "run3d.sh: load after: $(uptime | sed 's/.*load average/load average/')"
python3 - "$work/results.txt" <<'EOF'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
one = next(int(r[7]) for r in rows if r[2] == "one")
sizes = []
for r in rows:
    if r[2] != "one" and r[0] not in sizes:
        sizes.append(r[0])
print("\nmedians over rounds; one thread; memory: (peak RSS - %.1f MiB of a one-grain run) / N" % (one / 1024))
print("%-8s %9s %6s %12s %10s %10s %10s" % ("size", "N", "runs", "ns/p-step", "x smallest", "contacts/N", "B/grain"))
first = None
for s in sizes:
    rs = [r for r in rows if r[0] == s and r[2] != "one"]
    n = int(rs[0][1])
    ns = statistics.median(1e9 * float(r[5]) / float(r[6]) for r in rs)
    rss = statistics.median(int(r[7]) for r in rs)
    ct = statistics.median(int(r[8]) for r in rs) / n
    first = first or ns
    print("%-8s %9d %6d %12.1f %10.2f %10.2f %10.0f" % (s, n, len(rs), ns, ns / first, ct,
                                                        (rss - one) * 1024.0 / n))
EOF
