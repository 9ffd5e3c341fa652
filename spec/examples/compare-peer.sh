#!/usr/bin/env bash
# sylva's §1 frame against the GL speed peer, in one session: the peer (the
# same triangles, matrices and textures through Mesa's llvmpipe, one
# thread) for RUNS frames, then `sylva bench broadleaf-1m --runs RUNS`;
# prints both medians and their ratio (`spec/performance.md`, "Writing a
# render's files").
#
#   spec/examples/compare-peer.sh PEER_PYTHON PEER_SCRIPT [RUNS]
#
# PEER_PYTHON: a Python with moderngl, glcontext, numpy and pillow (the
# peer's header says how to set one up); PEER_SCRIPT: gl_peer.py; RUNS:
# runs and peer frames (default 5). Environment: SYLVA, the program (default
# target/release/sylva); PEER_EXPORT, the peer's input (default
# target/peer/broadleaf-1m-export, written with `sylva export` when absent).
set -euo pipefail

if [ $# -lt 2 ] || [ $# -gt 3 ]; then
    sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
fi
python=$1
script=$2
runs=${3:-5}
sylva=${SYLVA:-target/release/sylva}
export_dir=${PEER_EXPORT:-target/peer/broadleaf-1m-export}

case $runs in
    '' | *[!0-9]* | 0) echo "compare-peer: RUNS must be a positive whole number, not '$runs'" >&2; exit 2 ;;
esac
for f in "$python" "$script" "$sylva"; do
    if [ ! -e "$f" ]; then
        echo "compare-peer: $f does not exist" >&2
        exit 2
    fi
done
if [ ! -f "$export_dir/scene.obj" ]; then
    "$sylva" export broadleaf-1m --out "$(dirname "$export_dir")" --width 1024 --height 768 -q
fi

peer=$(LIBGL_ALWAYS_SOFTWARE=1 GALLIUM_DRIVER=llvmpipe LP_NUM_THREADS=1 \
    "$python" "$script" "$export_dir" --frames "$runs" | tail -n 1)
bench=$("$sylva" bench broadleaf-1m --runs "$runs")

peer_s=$(printf '%s' "$peer" | "$python" -c 'import json, sys; print(json.load(sys.stdin)["median_s"])')
build_s=$(printf '%s\n' "$bench" | awk '$1 == "scene" && $2 == "build" { print $3 }')
render_s=$(printf '%s\n' "$bench" | awk '$1 == "render" { print $2 }')
if [ -z "$render_s" ] || [ -z "$peer_s" ]; then
    echo "compare-peer: could not read the medians" >&2
    printf '%s\n%s\n' "$peer" "$bench" >&2
    exit 1
fi

echo "peer:  $peer"
printf '%s\n' "$bench" | sed 's/^/sylva: /'
awk -v s="$render_s" -v p="$peer_s" -v b="$build_s" 'BEGIN {
    printf "sylva render %.4f s, peer frame %.4f s (medians of %s): sylva/peer = %.2f\n", s, p, "'"$runs"'", s / p
    if (b != "") printf "with the scene build (%.4f s): %.2f\n", b, (s + b) / p
}'
