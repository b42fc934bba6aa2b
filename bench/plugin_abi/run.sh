#!/usr/bin/env bash
# The plugin ABI's cost (DESIGN.md, "Speed through a function pointer"): the dlopen'd chain
# hertz -> tsuji -> coulomb -> rolling a, called once per batch through function pointers,
# against the same laws fused and compiled into the core (`granite run --fused`). The two
# should be within noise. The scene is the peer benchmark's (bench/peers/granite_belt.cfg,
# ~21k particles, E = 10 GPa, dt = 1e-6 s, output off), one thread.
#
#   bench/plugin_abi/run.sh               # RUNS=5 interleaved pairs of STEPS=2000 steps
#
# If this granite has no --fused option, it says so and exits 0 without timing anything.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
peers=$root/bench/peers
granite=${GRANITE:-$root/build/granite}
runs=${RUNS:-5}
steps=${STEPS:-2000}
work=${WORK:-$(mktemp -d /tmp/granite-abi.XXXXXX)}
TIME=/usr/bin/time
[ -x "$granite" ] || { echo "plugin_abi/run.sh: no granite at $granite (build first or set GRANITE)" >&2; exit 1; }
help=$("$granite" run --help 2>&1 || true)
if ! grep -q -- '--fused' <<< "$help"; then
    echo "plugin_abi/run.sh: SKIPPED: '$granite run' has no --fused option (no fused build of the"
    echo "  contact laws to compare the dlopen'd chain with); nothing was timed."
    exit 0
fi
mkdir -p "$work"
gzip -dc "$peers/packing.csv.gz" > "$work/packing.csv"
dur=$(python3 -c "print(repr($steps * 1e-6))")
n=$(($(wc -l < "$work/packing.csv") - 1))
: > "$work/results.txt"
echo "plugin_abi/run.sh: N = $n, $steps steps, $runs interleaved pairs; load $(uptime | sed 's/.*load average: //')"
for r in $(seq 1 "$runs"); do
    for variant in chain fused; do
        extra=()
        [ "$variant" = fused ] && extra=(--fused)
        "$TIME" -f '%e %U %S' -o "$work/time.txt" "$granite" run "$peers/granite_belt.cfg" \
            --quiet --threads 1 "${extra[@]}" --set "particles.[0].path=$work/packing.csv" \
            --set "stages.[0].duration=$dur" -o "$work/out_$variant" > "$work/log.txt" 2>&1 || {
            tail -5 "$work/log.txt" >&2; echo "plugin_abi/run.sh: $variant run failed" >&2; exit 1; }
        read -r wall user sys < <(tail -1 "$work/time.txt")
        echo "$variant $wall $user $sys" >> "$work/results.txt"
        printf '  %-6s run %d  wall %7.2f s  cpu %7.2f s\n' "$variant" "$r" "$wall" \
            "$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')"
    done
done
python3 - "$work/results.txt" "$n" "$steps" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
n, steps = int(sys.argv[2]), int(sys.argv[3])
med = {}
for v in ("chain", "fused"):
    w = [float(r[1]) for r in rows if r[0] == v]
    c = [float(r[2]) + float(r[3]) for r in rows if r[0] == v]
    med[v] = (statistics.median(w), statistics.median(c))
    print("%-6s median wall %.2f s (%.3f M particle-steps/s), cpu %.2f s (%.3f M/s)"
          % (v, med[v][0], n * steps / med[v][0] / 1e6, med[v][1], n * steps / med[v][1] / 1e6))
print("chain/fused time: wall %.3f, cpu %.3f (1 = no cost for the function pointers)"
      % (med["chain"][0] / med["fused"][0], med["chain"][1] / med["fused"][1]))
PY
