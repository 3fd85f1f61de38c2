"""Per-predicate decision thresholds, calibrated on held-out transitions and stored in config.json.

The relation decoder's probabilities are not calibrated by training alone (classes are very
unbalanced: most ordered pairs are not `inside` or `blocking`). A per-predicate threshold that
maximises F1 on held-out data is what turns probabilities into the facts the planner reads.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import torch

from p2p_tamp.model.checkpoint import CONFIG_FILE, read_config, write_json
from p2p_tamp.model.metrics import PredicateCounts, merge_counts, predicate_counts
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.vocabulary import PREDICATES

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
