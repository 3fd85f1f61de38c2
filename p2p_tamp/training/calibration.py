"""Per-predicate decision thresholds, calibrated on held-out transitions and stored in config.json.

The relation decoder's probabilities are not calibrated by training alone (classes are very
unbalanced: most ordered pairs are not `inside` or `blocking`). A per-predicate threshold that
maximises F1 on held-out data is what turns probabilities into the facts the planner reads.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import torch

from p2p_tamp.model.checkpoint import CONFIG_FILE, read_config, write_json
from p2p_tamp.model.metrics import PredicateCounts, merge_counts, pair_mask, predicate_counts
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.model.scaling import SCALING_KEY
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.vocabulary import (
    FEASIBILITY_PREDICATES,
    PREDICATES,
    SPATIAL_PREDICATES,
    UNARY_PREDICATES,
)

GRID = tuple(round(0.05 * i, 2) for i in range(1, 20))  # 0.05 … 0.95


def calibrate_thresholds(
    model: RDModel, data: TransitionBatch, batch_size: int = 64
) -> dict[str, float]:
    """The threshold in GRID that maximises each predicate's F1 on `data` (relations at t)."""
    model.eval()
    counts: dict[float, dict[str, PredicateCounts]] = {t: {} for t in GRID}
    with torch.inference_mode():
        for start in range(0, len(data), batch_size):
            b = data.index(torch.arange(start, min(start + batch_size, len(data))))
            relations = model.decode(model.encode(b.points_t, b.mask))
            for t in GRID:
                table = predicate_counts(
                    relations,
                    b.unary_t,
                    b.spatial_t,
                    b.feasibility_t,
                    b.mask,
                    dict.fromkeys(PREDICATES, t),
                )
                counts[t] = merge_counts(counts[t], table)
    names = counts[GRID[0]].keys()
    # ties go to the threshold nearest 0.5, so a predicate never seen keeps the neutral default
    return {n: max(GRID, key=lambda t: (counts[t][n].f1, -abs(t - 0.5))) for n in names}


def store_thresholds(directory: Path | str, thresholds: dict[str, float]) -> None:
    """Write `thresholds` into the checkpoint's config.json (weights untouched)."""
    config = dataclasses.replace(read_config(directory), thresholds=dict(thresholds))
    write_json(Path(directory) / CONFIG_FILE, config.to_dict())


def calibrate_scaling(
    model: RDModel, sets: Sequence[TransitionBatch], batch_size: int = 64, steps: int = 200
) -> dict[str, tuple[float, float]]:
    """Per predicate, the Platt scaling (a, b) of `model.scaling.ScoreScaling` that maximises
    the likelihood of the labels at t in `sets` together (real objects, ordered pairs of
    distinct ones)."""
    model.eval()
    logits: dict[str, list[torch.Tensor]] = {n: [] for n in PREDICATES}
    labels: dict[str, list[torch.Tensor]] = {n: [] for n in PREDICATES}
    with torch.inference_mode():
        for data, start in ((d, s) for d in sets for s in range(0, len(d), batch_size)):
            b = data.index(torch.arange(start, min(start + batch_size, len(data))))
            out = model.decode_logits(model.encode(b.points_t, b.mask))
            pairs = pair_mask(b.mask)
            for names, got, true, where in (
                (UNARY_PREDICATES, out.unary, b.unary_t, b.mask),
                (SPATIAL_PREDICATES, out.spatial, b.spatial_t, pairs),
                (FEASIBILITY_PREDICATES, out.feasibility, b.feasibility_t, pairs),
            ):
                for i, name in enumerate(names):
                    logits[name].append(got[..., i][where])
                    labels[name].append(true[..., i][where])
    fitted = {}
    for name in PREDICATES:
        x, y = torch.cat(logits[name]), torch.cat(labels[name])
        if not (0 < float(y.sum()) < len(y)):
            continue  # one class only: nothing to fit, the raw probabilities stay
        fitted[name] = _platt(x, y, steps)
    return fitted


def _platt(x: torch.Tensor, y: torch.Tensor, steps: int) -> tuple[float, float]:
    """(a, b) minimising the binary cross-entropy of σ(a·x + b) against labels y."""
    ab = torch.tensor([1.0, 0.0], requires_grad=True)
    optimiser = torch.optim.LBFGS([ab], max_iter=steps, line_search_fn="strong_wolfe")

    def closure() -> torch.Tensor:
        optimiser.zero_grad()
        loss = torch.nn.functional.binary_cross_entropy_with_logits(ab[0] * x + ab[1], y)
        loss.backward()
        return loss

    optimiser.step(closure)
    a, b = ab.detach().tolist()
    return round(a, 4), round(b, 4)


def store_scaling(directory: Path | str, scaling: dict[str, tuple[float, float]]) -> None:
    """Write `scaling` into the checkpoint's config.json extra (weights untouched)."""
    config = read_config(directory)
    extra = {**config.extra, SCALING_KEY: {k: list(v) for k, v in scaling.items()}}
    write_json(Path(directory) / CONFIG_FILE, dataclasses.replace(config, extra=extra).to_dict())
