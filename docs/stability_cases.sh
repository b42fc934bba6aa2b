#!/bin/bash
# Runs every case of issue #21 as a hostile new user would and prints, per case, the exit
# code and the first line granite said: the source of the table in docs/stability.md.
#   docs/stability_cases.sh [BUILD]      (default build/; 2 threads, no packing cache)
set -u
G=$(cd "${1:-build}" && pwd)/granite
W=$(mktemp -d /tmp/granite-cases-XXXXXX)
export GRANITE_THREADS=2 GRANITE_NO_CACHE=1
cd "$W" || exit 1
head2d='dimension = 2;
gravity = [0.0, -9.81];
materials = ( { name = "glass"; density = 2500.0; E = 1.0e7; nu = 0.25; } );
contact = { normal = { law = "hertz"; }; damping = { law = "tsuji"; e = 0.5; }; };'
floor='walls = ( { name = "floor"; law = "wall"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },
  { name = "left"; law = "wall"; point = [-0.05, 0.0]; normal = [1.0, 0.0]; } );'
short='time = { step = "auto"; duration = 0.002; };
output = { figures = false; };'
scene() { printf '%s\n%s\n%s\n%s\n' "$head2d" "$floor" "$1" "${2:-$short}" > "$3"; }
fill='particles = ( { generator = "random"; count = 30; min = [-0.04, 0.0]; max = [0.04, 0.04];
  radius = [0.002, 0.003]; seed = 3; } );'
csv() { printf 'particles = ( { generator = "file"; path = "%s"; } );' "$1"; }

# one case: NAME, then the command; prints "NAME | rc | first line"
case_() {
    local name=$1; shift
    local out rc
    out=$(timeout 120 "$@" 2>&1); rc=$?
    printf '%s | %s | %s\n' "$name" "$rc" "$(printf '%s\n' "$out" | grep -v '^granite: warning' |
        grep -m1 . | sed "s|$W/||g" | cut -c1-300)"
}

# 1. no particles, an explicit step; empty and header-only particle files
scene 'particles = ( );' 'time = { step = 1.0e-5; duration = 0.001; };' empty.cfg
case_ "no particles, time.step = 1e-5: run" "$G" run empty.cfg -o empty -q
case_ "no particles: check" "$G" check empty.cfg
: > none.csv; printf 'x,y,r\n' > header.csv
scene "$(csv none.csv)" "" nonecsv.cfg; scene "$(csv header.csv)" "" headcsv.cfg
case_ "empty particle CSV" "$G" run nonecsv.cfg -o o1 -q
case_ "header-only particle CSV" "$G" run headcsv.cfg -o o2 -q
# 2. the initial state
scene 'particles = ( { generator = "points"; x = [0.0, 0.01, 0.003, 0.01]; r = [0.002, 0.002]; } );' "" overlap.cfg
case_ "overlap by half a radius" "$G" run overlap.cfg -o o3 -q
printf 'x,y,r\n0.0,0.01,0.002\n0.01,0.01,0.002\n0.0,0.01,0.002\n' > dup.csv
scene "$(csv dup.csv)" "" dup.cfg
case_ "duplicate centre in a CSV" "$G" run dup.cfg -o o4 -q
scene 'particles = ( { generator = "points"; x = [0.0, 0.01]; r = [0.002]; v = [0.0, -100.0]; } );' "" fast.cfg
case_ "a grain at 100 m/s into a wall" "$G" run fast.cfg -o o5 -q
case_ "the same, checks.initial = false (opt-out)" "$G" run fast.cfg -o o5b -q --set checks.initial=false --force
# 3. outside the walls, absurd radii
printf 'x,y,r\n0.0,0.01,0.002\n-0.08,0.01,0.002\n' > outside.csv
scene "$(csv outside.csv)" "" outside.cfg
case_ "a particle outside the walls (CSV)" "$G" run outside.cfg -o o6 -q
for r in 1e30 1e-300; do
    printf 'x,y,r\n0.0,0.01,%s\n' "$r" > "r$r.csv"; scene "$(csv "r$r.csv")" "" "r$r.cfg"
    case_ "radius $r m (CSV)" "$G" run "r$r.cfg" -o "o7$r" -q
done
# 4. errors of a stage's start, before anything is written
stages() { printf '%s\nstages = ( { name = "a"; duration = 0.001; }, { name = "b"; duration = 0.001; %s } );\n' "$fill" "$1"; }
scene "$(stages 'walls = { floor = { sped = 1.0; }; };')" "output = { figures = false; };" typo.cfg
scene "$(stages 'walls = { flor = { speed = 1.0; }; };')" "output = { figures = false; };" unknown.cfg
scene "$(stages '')" "output = { figures = false; };" good4.cfg
"$G" run good4.cfg -o used4 -q
cp -r used4 used4.before
case_ "a typo in a stage's wall override: check" "$G" check typo.cfg
case_ "a typo in a stage's wall override: run --overwrite into a used folder" "$G" run typo.cfg -o used4 -q --overwrite
case_ "a stage naming an unknown wall" "$G" run unknown.cfg -o used4 -q --overwrite
diff -r used4 used4.before > /dev/null && echo "(earlier run in used4: byte-identical)"
printf '%s\nwalls = ( { name = "floor"; law = "wall"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },\n  { name = "floor"; law = "wall"; point = [0.0, 0.1]; normal = [0.0, -1.0]; } );\n%s\n%s\n' "$head2d" "$fill" "$short" > dupwall.cfg
case_ "duplicate wall names: check" "$G" check dupwall.cfg
case_ "duplicate wall names: run" "$G" run dupwall.cfg -o o8 -q
# 5. --resume: another run's checkpoint, an edited scenario
scene "$fill" 'time = { step = "auto"; duration = 0.004; }; output = { every = 0.001; figures = false; };' res.cfg
"$G" run res.cfg -o runA -q; "$G" run res.cfg -o runB -q
cp runB/checkpoint.ckpt runA/
case_ "--resume with another run's checkpoint" "$G" run --resume runA -q
"$G" run res.cfg -o runC -q; sed -i 's/-9.81/-9.00/; s/count = 30/count = 29/' res.cfg
case_ "--resume after the scenario was edited" "$G" run --resume runC -q
case_ "the same with --accept-changes" "$G" run --resume runC -q --accept-changes
# 6. integers on their true value
scene "$fill" "" int.cfg
case_ "--set particles.[0].count=4294967297" "$G" check int.cfg --set 'particles.[0].count=4294967297'
sed 's/count = 30/count = 4294967297/' int.cfg > int2.cfg
case_ "count = 4294967297 in the file" "$G" check int2.cfg
# 7. --force and a huge step
scene "$fill" 'time = { step = 1.0e-3; duration = 0.2; }; output = { every = 0.002; checkpoint_every = 0.004; figures = false; };' blow.cfg
case_ "--force with a step 5.8 x the Rayleigh time" "$G" run blow.cfg -o blow -q --force
grep -qi 'nan\|inf' blow/walls.csv blow/*.vtu 2>/dev/null || echo "(no nan or inf in walls.csv or the frames)"
# 8. a reused output folder
scene "$fill" "" reuse.cfg
"$G" run reuse.cfg -o reuse -q
case_ "a new run into a used folder" "$G" run reuse.cfg -o reuse -q
case_ "the same with --overwrite" "$G" run reuse.cfg -o reuse -q --overwrite
case_ "granite compare with a run stopped by its guard" "$G" compare blow reuse
# 10. weak messages
printf 'dimension = 2;\ngravity = [0.0 -9.81];\n' > syntax.cfg
case_ "a syntax error" "$G" check syntax.cfg
mkdir -p adir
case_ "a directory as scenario" "$G" check adir
case_ "an option without its value" "$G" run res.cfg -o
grep -v '^dimension' reuse.cfg > nodim.cfg
case_ "no dimension" "$G" check nodim.cfg
printf '%s\n%s\n%s\n' "$head2d" "$floor" "$fill" > nostages.cfg
case_ "no stages section and no time.duration" "$G" check nostages.cfg
case_ "a key of the wrong type" "$G" check reuse.cfg --set 'time.duration="long"'
case_ "--set time.step=1e-5 replaces \"auto\"" "$G" check reuse.cfg --set time.step=1e-5
case_ "1e6 grains in a small region" "$G" check reuse.cfg --set 'particles.[0].count=1000000'
echo "work folder: $W"
