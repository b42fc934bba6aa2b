#!/usr/bin/env bash
# Whether two granite builds step the 3D column to the same bits: the lowest 17 % of
# packing3d.csv.gz (3980 spheres) on granite_column.cfg's belt floor for 5000 steps, in three
# variants (the deck; coulomb with a tangential dashpot, gamma_t = 1e-4; two threads; rolling
# "a" unclamped), and
# the final checkpoints' simulation state compared byte for byte (the run record at their end
# is left out: it names each build's plugin paths, docs/stability.md). Prints one line a
# variant and exits 1 if any differ.
#
#   bench/peers/bits3d.sh BUILD_A/granite BUILD_B/granite
#
# Each build finds its own plugins (a build folder's granite loads that folder's).
# CUT (0.17) the share of the column kept, DURATION (0.05 s) the run: CUT=1 DURATION=0.01
# checks the whole column (23 000 spheres), large enough for the spatial sort (8192 on).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -eq 2 ] || { echo "usage: bits3d.sh GRANITE_A GRANITE_B" >&2; exit 2; }
a=$1 b=$2
work=$(mktemp -d /tmp/granite-bits3d.XXXXXX)
gzip -dc "$here/packing3d.csv.gz" > "$work/p.csv"
cut=${CUT:-0.17} duration=${DURATION:-0.05}
python3 "$here/make_packing3d.py" "$work/p.csv" "$work/scene" --cut "$cut" >/dev/null
differ=0
# a checkpoint without its run record: [...][record][record length u64][checksum u64]
state_of() {
    python3 -c 'import struct,sys
b=open(sys.argv[1],"rb").read()
rn=struct.unpack("<Q",b[-16:-8])[0]
sys.stdout.buffer.write(b[:len(b)-16-rn])' "$1"
}
variant() {
    local name=$1
    shift
    for bin in a b; do
        local exe=$a
        [ $bin = a ] || exe=$b
        "$exe" run "$here/granite_column.cfg" --quiet \
            --set "particles.[0].path=$work/scene/packing.csv" --set "stages.[0].duration=$duration" \
            --set "output.checkpoint_every=$duration" "$@" -o "$work/$name.$bin" > "$work/$name.$bin.log" 2>&1 ||
            { echo "bits3d: $name: $exe failed, log $work/$name.$bin.log" >&2; exit 1; }
    done
    if cmp -s <(state_of "$work/$name.a/checkpoint.ckpt") <(state_of "$work/$name.b/checkpoint.ckpt"); then
        echo "bits3d: $name: checkpoints identical"
    else
        echo "bits3d: $name: checkpoints DIFFER"
        differ=1
    fi
}
variant deck --threads 1
variant gamma_t --threads 1 --set contact.tangential.gamma_t=1e-4
variant threads2 --threads 2
variant raw_rolling --threads 1 --set contact.rolling.clamp=false
rm -rf "$work"
exit $differ
