#!/bin/sh
# The main job as a new user meets it (issue 22's "the default run's report on a fresh
# clone"): clones this repository's HEAD (or COMMIT) into a new folder, runs README's first
# command there with an empty packing cache, and prints what README and docs/accuracy.md
# quote of it: the command's wall and CPU time, the run's stepping line, the grains, frames
# and their sizes, and the report's checks.
#   bench/accuracy/fresh_clone.sh                 # the stiff default: about an hour on 2 cores
#   ARGS="--preset fast --set stages.[1].duration=0.2" bench/accuracy/fresh_clone.sh
#                                                 # a quick look at the same path
# Environment: WORK (default build/bench-fresh-clone; removed and made again), COMMIT (default
# HEAD), ARGS (more arguments for `granite run`, for a shorter check; the quoted numbers ran
# without). Needs what .ci/deps installs (it runs it, as README's command does: as root it
# installs what is missing).
set -e
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
work=${WORK:-$root/build/bench-fresh-clone}
commit=$(git -C "$root" rev-parse --short "${COMMIT:-HEAD}")
rm -rf "$work"
mkdir -p "$work"
git clone -q "$root" "$work/granite"
git -C "$work/granite" checkout -q "$commit"
cd "$work/granite"
# README's command, word for word, with the cache in a new folder so the packing is made
GRANITE_CACHE_DIR="$work/cache" /usr/bin/time -f "%e %U %S" -o "$work/time" sh -c \
  "bash .ci/deps && cmake -S . -B build && cmake --build build -j2 && ./build/granite run ${ARGS:-}" \
  > "$work/log" 2>&1 || { tail -20 "$work/log"; exit 1; }
read -r wall user sys < "$work/time"
echo "fresh_clone.sh: commit $commit, README's command${ARGS:+ + $ARGS}: $wall s of wall clock, $user s user + $sys s system CPU (deps, build, packing, run)"
grep "stepping took\|granite: done" "$work/log"
grep -o "Recorded stage.*weight [0-9.]* N" out/report.md
n=$(ls out/particles_*.vtp | wc -l)
pmb=$(cat out/particles_*.vtp | wc -c)
cmb=$(cat out/contacts_*.vtp 2>/dev/null | wc -c)
echo "frames: $n; particle frames $((pmb / 1000000)) MB, contact networks $((cmb / 1000000)) MB"
sed -n '/^| check/,/^$/p' out/report.md
echo "run folder: $work/granite/out; load average $(cut -d' ' -f1-3 /proc/loadavg)"
