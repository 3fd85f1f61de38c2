#!/usr/bin/env bash
# Issue 32, part 3: the extent decoder of a checkpoint (p2p_tamp.model.extent). Datasets with the
# simulator's exact boxes, masks as a segmenter gives them: 4,000 transitions each exact and
# eroded or dilated by kernels 5 and 10 (`p2p generate --mask-kernel`), and 600 of each for
# validation; then the decoder trained on the checkpoint's frozen encoder, written beside it.
# Usage: scripts/extent-recipe.sh [CHECKPOINT ...]   (default: learned_models/delta)
# P2P_THREADS (default 2): torch threads of training. P2P_EXTENT_OUT: where extent.pt and
# extent.json go instead of the checkpoint's folder (one checkpoint only).
set -euo pipefail
threads=${P2P_THREADS:-2}
make() {  # folder, then p2p generate's arguments (--resume: a finished one is kept as it is)
    local out=$1; shift
    p2p generate "$@" --workers 2 --shard-size 200 --out "$out" --resume
}
make data/box-k0 --task mixed --transitions 4000 --seed 40
make data/box-k5 --task mixed --transitions 4000 --seed 41 --mask-kernel 5
make data/box-k10 --task mixed --transitions 4000 --seed 42 --mask-kernel 10
make data/box-val-k0 --task mixed --transitions 600 --seed 43
make data/box-val-k5 --task mixed --transitions 600 --seed 44 --mask-kernel 5
make data/box-val-k10 --task mixed --transitions 600 --seed 45 --mask-kernel 10
for model in "${@:-learned_models/delta}"; do
    p2p train-extent --model "$model" ${P2P_EXTENT_OUT:+--out "$P2P_EXTENT_OUT"} \
        --data data/box-k0 --data data/box-k5 --data data/box-k10 \
        --val data/box-val-k0 --val data/box-val-k5 --val data/box-val-k10 \
        --epochs 80 --hidden 256 256 --threads "$threads"
done
