#!/usr/bin/env bash
# Issue 32, part 3: the noise stage. From each variant's shipped checkpoint, every weight (the
# encoder too: it is what sees the noisy clouds) trained 2 more epochs on 18,000 transitions whose
# masks were as given by the noise model: a third exact, a third eroded or dilated by kernel 5,
# a third by kernel 10 (`p2p generate --mask-kernel`), Adam lr 1e-4 cosine-annealed to 0, seed 0,
# the moved object's relations weighted 4x. Into runs/<variant>-noise, then evaluated as the
# shipped checkpoints were (thresholds calibrated on the exact-mask validation set), and on test
# sets of noisy masks. The datasets are made first when missing.
# Usage: scripts/noise-recipe.sh [VARIANT ...]   (default: delta absolute)
# P2P_THREADS (default 2): torch threads of training and evaluation.
# P2P_FREEZE=1: the second way of learned_models/README.md instead: the encoder kept, the rest
# trained 6 epochs at lr 2e-4 (its features computed once), into runs/<variant>-noise-frozen.
# P2P_EXACT=train: the exact-mask third replaced by the 24,000 training transitions (the third
# way; made with the shipped command when missing), into runs/<variant>-noise[-frozen]-train.
# P2P_SECOND_STAGE=1: the fourth way: after the first, the encoder kept, the rest trained 6
# epochs at lr 2e-4 on the 24,000 training transitions and the 12,000 noisy ones, into
# runs/<variant>-noise-2stage (then `scripts/extent-recipe.sh runs/<variant>-noise-2stage`).
set -euo pipefail
threads=${P2P_THREADS:-2}
how=(--epochs 2 --lr-decay-epochs 2 --lr 1e-4)
suffix=noise
if [[ ${P2P_FREEZE:-0} == 1 ]]; then
    how=(--freeze-encoder --epochs 6 --lr-decay-epochs 6 --lr 2e-4)
    suffix=noise-frozen
fi
variants=("${@:-delta absolute}")
read -r -a variants <<<"${variants[*]}"
make() {  # folder, then p2p generate's arguments (--resume: a finished one is kept as it is)
    local out=$1; shift
    p2p generate "$@" --workers 2 --shard-size 200 --out "$out" --resume
}
exact=${P2P_EXACT:-noise-k0}
[[ $exact == noise-k0 ]] || suffix=$suffix-$exact
make data/noise-k0 --task mixed --transitions 6000 --seed 25
[[ $exact != train ]] || make data/train --task mixed --transitions 24000 --seed 0
make data/noise-k5 --task mixed --transitions 6000 --seed 20 --mask-kernel 5
make data/noise-k10 --task mixed --transitions 6000 --seed 21 --mask-kernel 10
make data/val --task mixed --transitions 2000 --seed 1
make data/test --task mixed --transitions 2000 --seed 3
make data/test-k5 --task mixed --transitions 2000 --seed 23 --mask-kernel 5
make data/test-k10 --task mixed --transitions 2000 --seed 24 --mask-kernel 10
make data/traj8 --task mixed --transitions 300 --seed 2 --horizon 8
[[ ${P2P_SECOND_STAGE:-0} != 1 ]] || make data/train --task mixed --transitions 24000 --seed 0
for variant in "${variants[@]}"; do
    out=runs/$variant-$suffix
    [[ -f $out/weights.pt ]] || p2p train --data "data/$exact" --data data/noise-k5 \
        --data data/noise-k10 --val data/val --variant "$variant" --init "learned_models/$variant" \
        --moved-weight 4 --out "$out" "${how[@]}" --threads "$threads" --seed 0
    if [[ ${P2P_SECOND_STAGE:-0} == 1 ]]; then
        first=$out
        out=runs/$variant-noise-2stage
        [[ -f $out/weights.pt ]] || p2p train --data data/train --data data/noise-k5 \
            --data data/noise-k10 --val data/val --variant "$variant" --init "$first" \
            --freeze-encoder --moved-weight 4 --out "$out" --epochs 6 --lr-decay-epochs 6 \
            --lr 2e-4 --threads "$threads" --seed 0
    fi
    p2p eval-model --model "$out" --calibrate data/val --data data/test --data data/traj8 --card \
        --threads "$threads"
    # the noisy-mask test sets, for the shipped checkpoint and the new one
    p2p eval-model --model "learned_models/$variant" --data data/test-k5 --data data/test-k10 \
        --json --threads "$threads" >"$out/noisy-shipped.json"
    p2p eval-model --model "$out" --data data/test-k5 --data data/test-k10 --json \
        --threads "$threads" >"$out/noisy.json"
done
