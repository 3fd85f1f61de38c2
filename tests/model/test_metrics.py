import torch

from p2p_tamp.model.decoders import Relations
from p2p_tamp.model.metrics import (
    PredicateCounts,
    f1_scores,
    merge_counts,
    predicate_counts,
)


def test_predicate_f1_counts_only_real_pairs() -> None:
    k, m = 1, 3
    spatial_prob = torch.zeros(k, m, m, 9)
    spatial_label = torch.zeros(k, m, m, 9)
    spatial_prob[0, 0, 1, 0] = 0.9  # tp for "left"
    spatial_label[0, 0, 1, 0] = 1
    spatial_prob[0, 1, 0, 0] = 0.9  # fp
    spatial_label[0, 0, 2, 0] = 1  # involves absent object 2: ignored
    spatial_prob[0, 1, 1, 0] = 0.9  # diagonal: ignored
    rel = Relations(torch.zeros(k, m, 3), spatial_prob, torch.zeros(k, m, m, 2))
    mask = torch.tensor([[True, True, False]])
    counts = predicate_counts(
        rel, torch.zeros(k, m, 3), spatial_label, torch.zeros(k, m, m, 2), mask
    )
    assert counts["left"] == PredicateCounts(tp=1, fp=1, fn=0)
    assert abs(f1_scores(counts)["left"] - 2 / 3) < 1e-9
    assert counts["right"].f1 == 1.0  # never true, never predicted
    strict = predicate_counts(
        rel, torch.zeros(k, m, 3), spatial_label, torch.zeros(k, m, m, 2), mask, {"left": 0.95}
    )
    assert strict["left"] == PredicateCounts(tp=0, fp=0, fn=1)
    assert merge_counts(counts, strict)["left"] == PredicateCounts(1, 1, 1)
