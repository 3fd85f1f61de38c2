#!/usr/bin/env bash
# Issue 32, part 2: the interpenetration decoder of a checkpoint (p2p_tamp.model.interpenetration),
# the learned checker's placement predicate. Placement probes (`p2p generate --probes`: 8
# pick-and-place probes per observed state, most of them beside another object, each labelled
# with the simulator's overlap right after the teleport): 8,000 each with masks exact and eroded
# or dilated by kernels 5 and 10, 1,000 of each held out; then the decoder trained on the frozen
# checkpoint's hybrid rollout, written beside it with its threshold calibrated on the held-out
# probes.
# Usage: scripts/interpenetration-recipe.sh [CHECKPOINT ...]   (default: learned_models/delta)
# P2P_WORKERS (default 2): generation workers. P2P_THREADS (default 2): torch threads of
# training. P2P_INTERPENETRATION_OUT: where the decoder goes instead of the checkpoint's folder.
set -euo pipefail
workers=${P2P_WORKERS:-2}
threads=${P2P_THREADS:-2}
make() {  # folder, then p2p generate's arguments (--resume: a finished one is kept as it is)
    local out=$1; shift
    p2p generate "$@" --probes 8 --workers "$workers" --shard-size 500 --out "$out" --resume
}
make data/probe-k0 --task mixed --transitions 8000 --seed 50
make data/probe-k5 --task mixed --transitions 8000 --seed 51 --mask-kernel 5
make data/probe-k10 --task mixed --transitions 8000 --seed 52 --mask-kernel 10
make data/probe-val-k0 --task mixed --transitions 1000 --seed 53
make data/probe-val-k5 --task mixed --transitions 1000 --seed 54 --mask-kernel 5
make data/probe-val-k10 --task mixed --transitions 1000 --seed 55 --mask-kernel 10
for model in "${@:-learned_models/delta}"; do
    p2p train-interpenetration --model "$model" \
        ${P2P_INTERPENETRATION_OUT:+--out "$P2P_INTERPENETRATION_OUT"} \
        --data data/probe-k0 --data data/probe-k5 --data data/probe-k10 \
        --val data/probe-val-k0 --val data/probe-val-k5 --val data/probe-val-k10 \
        --epochs 30 --threads "$threads"
done
