#!/usr/bin/env bash
# Issue 34's overhead figure: the same packing cells (3 methods x 2 sizes x 20 trials) on the
# local workers and then on a local Ray cluster of this machine's CPUs, one after the other
# (run it on a quiet machine), each run's wall time, and `p2p compare-runs` between them.
# Usage: scripts/ray-overhead.sh [OUT]   (default runs/ray-overhead; replaced)
set -euo pipefail
out=${1:-runs/ray-overhead}
cells=(--suite packing --limit-methods points2plans greedy pairwise-rd --objects 2 3
    --trials 20 --threads 1 --seed 0)
rm -rf "$out"
for run in local ray; do
    where=(--workers 2)
    [[ $run == ray ]] && where=(--ray local)
    start=$(date +%s%N)
    p2p evaluate "${cells[@]}" "${where[@]}" --out "$out/$run" >/dev/null
    echo "$run: $((($(date +%s%N) - start) / 1000000)) ms wall"
done
p2p compare-runs "$out/local" "$out/ray"
