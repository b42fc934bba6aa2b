#!/bin/sh
# The accuracy study in one command (docs/accuracy.md): builds bench_accuracy and runs it.
#   bench/accuracy/run.sh [--quick] [--out DIR] [other bench_accuracy options]
# Full pass (reference at E = 1e10 Pa): about 11 CPU minutes on one core; --quick
# (reference at 1e9 Pa): about 5. Results: DIR (default build/bench-accuracy-results)
# holds collisions.csv, scene.csv, collisions.png, scene.png, summary.md.
# BUILD (default: build) names the CMake build folder.
set -e
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${BUILD:-$root/build}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo
fi
cmake --build "$build" --target bench_accuracy -j"${JOBS:-2}"
out="$build/bench-accuracy-results"
for a in "$@"; do
  [ "$prev" = "--out" ] && out=$a
  prev=$a
done
mkdir -p "$out"
start=$(date +%s)
"$build/bench/accuracy/bench_accuracy" --out "$out" "$@"
echo "run.sh: $(( $(date +%s) - start )) s wall clock; load average now: $(cut -d' ' -f1-3 /proc/loadavg)"
