#!/bin/sh
# The fast preset against the paper's stiffness on the full belt-vortex scene (issue 22,
# docs/accuracy.md). Runs the embedded default scene with --preset fast (E = 10 MPa) on
# SEEDS packings (seeds 2015, 2016, ...) and once with --preset paper (E = 10 GPa, seed
# 2015), then prints each measured number of the report (summary.csv) side by side:
# fast: mean over the seeds with a 95 % interval between seeds; paper: the run's time mean
# with its batch-mean interval; and the difference.
#   bench/accuracy/full_scene.sh            # SEEDS=3 fast runs + the paper run
#   SCENARIO=studies/belt_vortex/scenarios/belt_vortex_psi0.cfg SEEDS=1 PAPER=0 \
#     bench/accuracy/full_scene.sh          # the psi = 0 scene's report, fast preset only
#   E=1e8 PAPER_DIR=<paper run> bench/accuracy/full_scene.sh
#                                           # a stiffer candidate preset against the paper run
# Environment: SEEDS (3), LOADING (loading-stage duration, s; default the scenario's),
# OUT (build/bench-full-scene), THREADS (1), PAPER_DIR (reuse a finished paper run's
# folder instead of running it: the paper run takes hours on 2 cores), PAPER=0 (no paper
# run), SCENARIO (a scenario file instead of the embedded default; its runs are named
# after it), BUILD (build), E (the particles' Young's modulus in Pa instead of the
# scenario's; the runs are named E<value>_fast_<seed> and the step follows from it), SEED
# (run that one seed only, so that seeds can run side by side as separate jobs).
# Finished runs (a summary.csv in their folder) are not run again, and an unfinished one (a
# checkpoint but no summary.csv: stopped, killed, the session over) is resumed from its
# checkpoint with `granite run --resume`, so the script can be started again at any time;
# each piece's CPU and wall seconds go on a line of DIR.time, which full_scene.py adds up.
set -e
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${BUILD:-$root/build}
out=${OUT:-$build/bench-full-scene}
seeds=${SEEDS:-3}
threads=${THREADS:-1}
[ -f "$build/CMakeCache.txt" ] || cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$build" -j"${JOBS:-2}" >/dev/null   # the CLI and the plugins it loads
mkdir -p "$out"
set --
[ -n "$SCENARIO" ] && set -- "$SCENARIO"
[ -n "$LOADING" ] && set -- "$@" --set "stages.[1].duration=$LOADING"
# without E the runs are the fast preset's (the scenario files are the stiff one since the
# measurements below made it the default)
if [ -n "$E" ]; then set -- "$@" --set "materials.[0].E=$E"; else set -- "$@" --preset fast; fi
tag=
[ -n "$SCENARIO" ] && tag=$(basename "$SCENARIO" .cfg)_
[ -n "$E" ] && tag=${tag}E${E}_

# one run into $1 unless it finished before, resumed if it had begun; its CPU and wall
# seconds appended to $1.time
run_one() {
  dir=$1; shift
  if [ -f "$dir/summary.csv" ]; then return 0; fi
  if [ -f "$dir/checkpoint.ckpt" ]; then
    echo "full_scene.sh: resuming $dir" >&2
    /usr/bin/time -a -f "%U %S %e" -o "$dir.time" "$build/granite" run --resume "$dir" \
      --threads "$threads" --quiet
    return
  fi
  rm -rf "$dir" "$dir.time"
  /usr/bin/time -a -f "%U %S %e" -o "$dir.time" "$build/granite" run --threads "$threads" \
    --quiet -o "$dir" "$@"
}

k=0
[ -n "$SEED" ] && k=$((SEED - 2015)) && seeds=$((k + 1))
what="fast preset"; [ -n "$E" ] && what="E = $E Pa"
while [ "$k" -lt "$seeds" ]; do
  seed=$((2015 + k))
  echo "full_scene.sh: $what, seed $seed" >&2
  run_one "$out/${tag}fast_$seed" "$@" --set "particles.[0].seed=$seed"
  k=$((k + 1))
done
paper=${PAPER_DIR:-$out/${tag}paper_2015}
if [ -z "$PAPER_DIR" ] && [ "${PAPER:-1}" != 0 ]; then
  echo "full_scene.sh: paper preset (E = 10 GPa), seed 2015: hours" >&2
  run_one "$paper" "$@" --preset paper
fi
# without a finished paper run the table shows the fast runs alone
if [ -f "$paper/summary.csv" ]; then set -- --paper "$paper"; else set --; fi
/usr/bin/python3 "$here/full_scene.py" "$@" "$out"/"${tag}"fast_*/   # the folders, not .time files
echo "commit $(git -C "$root" rev-parse --short HEAD); load average $(cut -d' ' -f1-3 /proc/loadavg)"
