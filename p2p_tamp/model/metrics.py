"""Data-agnostic evaluation helpers: per-predicate F1 and pose error.

Counts are accumulated over batches (`PredicateCounts.add`) so F1 is computed over a whole
validation set, not averaged per batch.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import torch
from torch import Tensor

from p2p_tamp.model.decoders import Relations
from p2p_tamp.vocabulary import FEASIBILITY_PREDICATES, SPATIAL_PREDICATES, UNARY_PREDICATES


@dataclass(frozen=True)
class PredicateCounts:
    """True positives, false positives and false negatives for one predicate."""

    tp: int = 0
    fp: int = 0
    fn: int = 0

    def add(self, other: PredicateCounts) -> PredicateCounts:
        return PredicateCounts(self.tp + other.tp, self.fp + other.fp, self.fn + other.fn)

    @property
    def f1(self) -> float:
        """2·tp / (2·tp + fp + fn); 1.0 when the predicate never occurs and is never predicted."""
        denominator = 2 * self.tp + self.fp + self.fn
        return 1.0 if denominator == 0 else 2 * self.tp / denominator


def _counts(prob: Tensor, label: Tensor, valid: Tensor, threshold: float) -> PredicateCounts:
    predicted = (prob > threshold) & valid
    truth = (label > 0.5) & valid
    return PredicateCounts(
        tp=int((predicted & truth).sum()),
        fp=int((predicted & ~truth).sum()),
        fn=int((~predicted & truth).sum()),
    )


def predicate_counts(
    relations: Relations,
    unary: Tensor,
    spatial: Tensor,
    feasibility: Tensor,
    mask: Tensor,
    thresholds: Mapping[str, float] | None = None,
    pairs: Tensor | None = None,
) -> dict[str, PredicateCounts]:
    """Counts per predicate name over the objects in `mask` (unary) and over `pairs` (binary).

    relations: probabilities; unary (K, M, 3), spatial (K, M, M, 9), feasibility (K, M, M, 2) 0/1
    labels; mask (K, M) bool; thresholds per predicate name (default 0.5); pairs (K, M, M) bool,
    by default every ordered pair of distinct objects in `mask`.
    """
    thresholds = thresholds or {}
    if pairs is None:
        pairs = pair_mask(mask)
    result: dict[str, PredicateCounts] = {}
    heads = (
        (UNARY_PREDICATES, relations.unary, unary, mask),
        (SPATIAL_PREDICATES, relations.spatial, spatial, pairs),
        (FEASIBILITY_PREDICATES, relations.feasibility, feasibility, pairs),
    )
    for names, probs, labels, valid in heads:
        for i, name in enumerate(names):
            threshold = thresholds.get(name, 0.5)
            result[name] = _counts(probs[..., i], labels[..., i], valid, threshold)
    return result


def pair_mask(mask: Tensor) -> Tensor:
    """(B, M) object mask -> (B, M, M) mask of ordered pairs of distinct present objects."""
    eye = torch.eye(mask.shape[1], dtype=torch.bool, device=mask.device)
    return mask.unsqueeze(2) & mask.unsqueeze(1) & ~eye


def merge_counts(
    total: Mapping[str, PredicateCounts], new: Mapping[str, PredicateCounts]
) -> dict[str, PredicateCounts]:
    """Element-wise sum of two count tables (missing names count as zero)."""
    names = dict.fromkeys([*total, *new])
    return {n: total.get(n, PredicateCounts()).add(new.get(n, PredicateCounts())) for n in names}


def f1_scores(counts: Mapping[str, PredicateCounts]) -> dict[str, float]:
    """Per-predicate F1 from accumulated counts."""
    return {name: c.f1 for name, c in counts.items()}
