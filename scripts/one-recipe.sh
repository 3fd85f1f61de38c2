#!/usr/bin/env bash
# Issue 32's one recipe: stage three (learned_models/README.md) for the variants named, from their
# shipped stage-two checkpoints, into runs/<variant>-stage3, each then evaluated as the shipped ones
# were. The datasets are made first when missing (the same commands and seeds as the shipped runs).
# Usage: scripts/one-recipe.sh [VARIANT ...]   (default: erd absolute pairwise)
# P2P_THREADS (default 2): torch threads of training and evaluation; 1 leaves a core to other work
# (oversubscribed torch threads slow down many times over).
set -euo pipefail
threads=${P2P_THREADS:-2}
variants=("${@:-erd absolute pairwise}")
read -r -a variants <<<"${variants[*]}"
make() {  # folder, then p2p generate's arguments (--resume: a finished one is kept as it is)
    local out=$1; shift
    p2p generate "$@" --workers 2 --shard-size 200 --out "$out" --resume
}
make data/train --task mixed --transitions 24000 --seed 0
make data/drawer --task drawer --transitions 4000 --seed 10 --weight close=0.35 --weight open=0.35 \
    --weight pick_and_place=0.75 --weight pick_and_toss=0.08
make data/val --task mixed --transitions 2000 --seed 1
make data/test --task mixed --transitions 2000 --seed 3
make data/traj8 --task mixed --transitions 300 --seed 2 --horizon 8
for variant in "${variants[@]}"; do
    out=runs/$variant-stage3
    [[ -f $out/weights.pt ]] || p2p train --data data/train --data data/drawer --val data/val \
        --variant "$variant" --init "learned_models/$variant" --freeze-encoder --moved-weight 4 \
        --out "$out" --epochs 6 --lr-decay-epochs 6 --lr 2e-4 --threads "$threads" --seed 0
    p2p eval-model --model "$out" --calibrate data/val --data data/test --data data/traj8 --card \
        --threads "$threads"
done
