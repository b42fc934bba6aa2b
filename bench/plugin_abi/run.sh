#!/usr/bin/env bash
# The plugin ABI's cost (DESIGN.md, "Speed through a function pointer"): the dlopen'd chain
# hertz -> tsuji -> coulomb -> rolling a (build/plugins/gr_*.so) against the same sources
# compiled into libgranite (cmake -DGRANITE_BUILTIN_PLUGINS=ON: registered without dlopen,
# same descriptors). The two should be within noise. The scene is the peer benchmark's
# (bench/peers/granite_belt.cfg, ~21k particles, E = 10 GPa, dt = 1e-6 s, output off).
#
#   bench/plugin_abi/run.sh          # RUNS=5 interleaved pairs of STEPS=2000 steps, ~3 min
#
# Environment: GRANITE (the dlopen build, default build/granite), GRANITE_BUILTIN (default
# build-builtin/granite; built there first when missing and BUILD=1, the default), THREADS
# (1), RUNS, STEPS, WORK. Without a builtin binary (BUILD=0 and none there) it says so and
# exits 0 without timing anything.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
peers=$root/bench/peers
granite=${GRANITE:-$root/build/granite}
builtin=${GRANITE_BUILTIN:-$root/build-builtin/granite}
runs=${RUNS:-5}
steps=${STEPS:-2000}
threads=${THREADS:-1}
work=${WORK:-$(mktemp -d /tmp/granite-abi.XXXXXX)}
TIME=/usr/bin/time
[ -x "$granite" ] || { echo "plugin_abi/run.sh: no granite at $granite (build first or set GRANITE)" >&2; exit 1; }
[ -x "$TIME" ] || { echo "plugin_abi/run.sh: no GNU time (bench/peers/install.sh)" >&2; exit 1; }
if [ ! -x "$builtin" ] && [ "${BUILD:-1}" = 1 ] && [ -z "${GRANITE_BUILTIN:-}" ]; then
    echo "plugin_abi/run.sh: building the builtin-plugin granite in $root/build-builtin"
    cmake -S "$root" -B "$root/build-builtin" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DGRANITE_TESTS=OFF -DGRANITE_BUILTIN_PLUGINS=ON > "$work/cmake.log" 2>&1 &&
        cmake --build "$root/build-builtin" -j2 >> "$work/cmake.log" 2>&1 ||
        { tail -20 "$work/cmake.log" >&2; exit 1; }
fi
if [ ! -x "$builtin" ]; then
    echo "plugin_abi/run.sh: SKIPPED: no builtin-plugin granite at $builtin (configure one with"
    echo "  cmake -B build-builtin -DGRANITE_BUILTIN_PLUGINS=ON); nothing was timed."
    exit 0
fi
mkdir -p "$work"
gzip -dc "$peers/packing.csv.gz" > "$work/packing.csv"
dur=$(python3 -c "print(repr($steps * 1e-6))")
n=$(($(wc -l < "$work/packing.csv") - 1))
# the two binaries must really differ in how they load the chain
chain_of() { "$1" check "$peers/granite_belt.cfg" --set "particles.[0].path=$work/packing.csv" 2>&1 || true; }
grep -q 'gr_normal_hertz\.so' <<< "$(chain_of "$granite")" ||
    { echo "plugin_abi/run.sh: $granite does not load hertz from a .so" >&2; exit 1; }
grep -q 'builtin:normal/hertz\.c' <<< "$(chain_of "$builtin")" ||
    { echo "plugin_abi/run.sh: $builtin does not have hertz compiled in" >&2; exit 1; }
: > "$work/results.txt"
echo "plugin_abi/run.sh: N = $n, $steps steps, $runs interleaved pairs, --threads $threads; load $(uptime | sed 's/.*load average: //')"
for r in $(seq 0 "$runs"); do         # round 0: 0 steps, the set-up time subtracted below
    d=$dur
    [ "$r" = 0 ] && d=0.0
    for variant in dlopen builtin; do
        bin=$granite
        [ "$variant" = builtin ] && bin=$builtin
        rm -rf "$work/out_$variant"   # a used folder is refused; removed untimed
        "$TIME" -f '%e %U %S' -o "$work/time.txt" "$bin" run "$peers/granite_belt.cfg" \
            --quiet --threads "$threads" --set "particles.[0].path=$work/packing.csv" \
            --set "stages.[0].duration=$d" -o "$work/out_$variant" > "$work/log.txt" 2>&1 || {
            tail -5 "$work/log.txt" >&2; echo "plugin_abi/run.sh: $variant run failed" >&2; exit 1; }
        read -r wall user sys < <(tail -1 "$work/time.txt")
        echo "$variant $r $wall $user $sys" >> "$work/results.txt"
        printf '  %-7s run %d  wall %7.2f s  cpu %7.2f s\n' "$variant" "$r" "$wall" \
            "$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')"
    done
done
echo "plugin_abi/run.sh: load after $(uptime | sed 's/.*load average: //')"
python3 - "$work/results.txt" "$n" "$steps" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
n, steps = int(sys.argv[2]), int(sys.argv[3])
med = {}
for v in ("dlopen", "builtin"):
    s0 = [r for r in rows if r[0] == v and r[1] == "0"][0]
    w = [float(r[2]) - float(s0[2]) for r in rows if r[0] == v and r[1] != "0"]
    c = [float(r[3]) + float(r[4]) - float(s0[3]) - float(s0[4])
         for r in rows if r[0] == v and r[1] != "0"]
    med[v] = (statistics.median(w), statistics.median(c), min(c), max(c))
    print("%-7s loop (run - 0-step run): median wall %6.2f s (%.3f M particle-steps/s), cpu %6.2f s (%.3f M/s; "
          "range %.2f-%.2f s)" % (v, med[v][0], n * steps / med[v][0] / 1e6, med[v][1],
                                  n * steps / med[v][1] / 1e6, med[v][2], med[v][3]))
print("dlopen/builtin time: wall %.3f, cpu %.3f (1 = the shared-object boundary costs nothing)"
      % (med["dlopen"][0] / med["builtin"][0], med["dlopen"][1] / med["builtin"][1]))
PY
