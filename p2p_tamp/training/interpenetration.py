"""Training the interpenetration decoder D_c (p2p_tamp.model.interpenetration) on a frozen
checkpoint.

Every probe of the given placements datasets (`p2p generate --probes`) is rolled out one step
with the checkpoint's hybrid rollout, as the optimiser rolls a candidate out: the latents z
after the step and the moved clouds' boxes are computed once. Its samples are the pairs
(placed object, another movable object it does not carry), labelled by the simulator's
overlap right after the teleport against `PENETRATION_TOLERANCE` (what execution calls an
interpenetration). The loss is the binary cross-entropy; the threshold is the one of best F1
on the held-out sets, pooled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch
from torch import Tensor

from p2p_tamp.data.shards import ShardError, read_dataset
from p2p_tamp.model.extent import cloud_geometry
from p2p_tamp.model.interpenetration import (
    InterpenetrationConfig,
    InterpenetrationDecoder,
    pair_geometry,
    placed_boxes,
)
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.progress import ProgressBar
from p2p_tamp.rollout.strategies import rollout
from p2p_tamp.training.heads import HeadTrainConfig, fit
from p2p_tamp.translate import ActionSequence
from p2p_tamp.vocabulary import PENETRATION_TOLERANCE, SPATIAL_PREDICATES, UNARY_PREDICATES

_MOVABLE = UNARY_PREDICATES.index("movable")
_INSIDE = SPATIAL_PREDICATES.index("inside")


@dataclass(frozen=True, eq=False)
class PlacementSamples:
    """N probes after their step: z (N, M, D); the clouds' shapes (N, M, SHAPE_DIM,
    `model.extent.cloud_geometry`) and boxes low, high (N, M, 3); placed (N,) slot; pairs
    (N, M) bool, the objects judged against the placed one; label (N, M) bool, the
    simulator's overlap beyond the tolerance."""

    z: Tensor
    shape: Tensor
    low: Tensor
    high: Tensor
    placed: Tensor
    pairs: Tensor
    label: Tensor

    def __len__(self) -> int:
        return len(self.z)

    def rows(self, index: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """z_a (B, D), z_b (B, M, D), geometry (B, M, G) of probes `index`."""
        placed = self.placed[index]
        n = torch.arange(len(index))
        shape, low, high = self.shape[index], self.low[index], self.high[index]
        geometry = pair_geometry(
            shape[n, placed], low[n, placed], high[n, placed], shape, low, high
        )
        z = self.z[index]
        return z[n, placed], z, geometry


def placement_samples(
    model: RDModel,
    directories: Sequence[str | Path],
    strategy: str = "hybrid",
    stream: TextIO | None = None,
) -> PlacementSamples:
    """Every probe of the placements datasets `directories`, rolled out one step by `model`."""
    sets = []
    for directory in directories:
        manifest, arrays = read_dataset(directory)
        if manifest.kind != "placements":
            raise ShardError(
                f"{directory}: holds {manifest.kind}; the interpenetration decoder learns from "
                "placement probes (p2p generate --probes P)"
            )
        sets.append(arrays)
    arrays = {k: np.concatenate([a[k] for a in sets]) for k in sets[0]}
    return roll_probes(model, arrays, strategy, stream)


def roll_probes(
    model: RDModel,
    arrays: dict[str, np.ndarray],
    strategy: str = "hybrid",
    stream: TextIO | None = None,
    chunk: int = 256,
) -> PlacementSamples:
    """Placement arrays (`data.shards.PLACEMENT_KEYS`) -> samples: each probe's step rolled out
    by `model` (`strategy`), the latents and the moved clouds' boxes after it. Consecutive
    probes of one observed state (`p2p generate --probes`) share its encoding."""
    n = len(arrays["mask"])
    mask = torch.from_numpy(arrays["mask"])
    placed = torch.from_numpy(arrays["moved"])
    zs, lows, highs = [], [], []
    progress = ProgressBar(math.ceil(n / chunk), "rolling the probes out", stream)
    for i in range(0, n, chunk):
        rows = slice(i, i + chunk)
        points = torch.from_numpy(arrays["points"][rows])
        actions = ActionSequence(
            torch.from_numpy(arrays["primitive"][rows])[:, None],
            placed[rows, None],
            torch.from_numpy(arrays["surface"][rows])[:, None],
            torch.from_numpy(arrays["params"][rows])[:, None],
        )
        # a state's probes follow each other: encode each state once
        first = np.ones(len(points), dtype=bool)
        first[1:] = (arrays["points"][rows][1:] != arrays["points"][rows][:-1]).any((1, 2, 3))
        state = torch.from_numpy(np.cumsum(first) - 1)
        with torch.inference_mode():
            features = model.encode_features(points[first], mask[rows][first])[state]
        result = rollout(strategy, model, points, mask[rows], actions, features=features)
        low, high = placed_boxes(
            points.amin(-2),
            points.amax(-2),
            result.displacements[:, -1],
            placed[rows],
            actions.params[:, 0, :2],
        )
        zs.append(result.z_final)
        lows.append(low)
        highs.append(high)
        progress.update(i // chunk + 1)
    movable = mask & torch.from_numpy(arrays["unary"][..., _MOVABLE] > 0.5)
    k = torch.arange(n)
    carried = torch.from_numpy(arrays["spatial"][..., _INSIDE] > 0.5)[k, :, placed]  # inside(o, m)
    pairs = movable & ~carried
    pairs[k, placed] = False
    label = torch.from_numpy(arrays["overlap"])[k, placed] > PENETRATION_TOLERANCE
    _, shape = cloud_geometry(torch.from_numpy(arrays["points"]))
    return PlacementSamples(
        torch.cat(zs), shape, torch.cat(lows), torch.cat(highs), placed, pairs, label & pairs
    )


def probabilities(decoder: InterpenetrationDecoder, samples: PlacementSamples) -> Tensor:
    """(N, M) the decoder's probability for every pair (meaningful where `samples.pairs`)."""
    with torch.inference_mode():
        return torch.sigmoid(decoder(*samples.rows(torch.arange(len(samples)))))


def box_overlap(samples: PlacementSamples) -> Tensor:
    """(N, M) the geometric reference: the clouds' boxes after the step overlap on every axis."""
    n = torch.arange(len(samples))
    low, high = samples.low, samples.high
    a_low, a_high = low[n, samples.placed, None], high[n, samples.placed, None]
    return ((low < a_high) & (a_low < high)).all(-1)


def scores(predicted: Tensor, samples: PlacementSamples) -> dict[str, float]:
    """Precision, recall and F1 of (N, M) bool predictions over the samples' pairs."""
    p, t = predicted[samples.pairs], samples.label[samples.pairs]
    tp = float((p & t).sum())
    precision = tp / max(float(p.sum()), 1.0)
    recall = tp / max(float(t.sum()), 1.0)
    f1 = 2 * precision * recall / max(precision + recall, 1e-9)
    return {"precision": round(precision, 4), "recall": round(recall, 4), "f1": round(f1, 4)}


def best_threshold(probability: Tensor, samples: PlacementSamples) -> float:
    """The threshold in 0.05..0.95 of best F1 over the samples' pairs."""
    candidates = [round(0.05 * i, 2) for i in range(1, 20)]
    return max(candidates, key=lambda c: scores(probability > c, samples)["f1"])


def _loss(decoder: InterpenetrationDecoder, samples: PlacementSamples, rows: Tensor) -> Tensor:
    logits = decoder(*samples.rows(rows))
    pairs = samples.pairs[rows]
    target = samples.label[rows].to(logits.dtype)
    return torch.nn.functional.binary_cross_entropy_with_logits(logits[pairs], target[pairs])


def train_interpenetration(
    latent_dim: int,
    train: PlacementSamples,
    val: dict[str, PlacementSamples],
    config: HeadTrainConfig,
    stream: TextIO | None = None,
) -> tuple[InterpenetrationDecoder, dict[str, Any]]:
    """Adam with a cosine-annealed learning rate; the threshold of best F1 on the pooled
    held-out sets (on the training set when there are none). Returns the decoder, its threshold
    set, and a report: per held-out set, pairs, positives, and precision / recall / F1 of the
    decoder and of the clouds' boxes overlapping (`box_overlap`)."""
    decoder, history, seconds = fit(
        lambda: InterpenetrationDecoder(InterpenetrationConfig(latent_dim, config.hidden)),
        lambda d, rows: _loss(d, train, rows),
        len(train),
        config,
        "interpenetration decoder",
        stream,
    )
    held_out = list(val.values()) or [train]
    pooled = PlacementSamples(*(torch.cat([getattr(s, f) for s in held_out]) for f in _FIELDS))
    threshold = best_threshold(probabilities(decoder, pooled), pooled)
    decoder = _with_threshold(decoder, threshold)
    report: dict[str, Any] = {
        "probes": len(train),
        "pairs": int(train.pairs.sum()),
        "positives": int(train.label.sum()),
        "seconds": round(seconds, 1),
        "loss": history,
        "threshold": threshold,
        "held_out": {
            name: {
                "pairs": int(s.pairs.sum()),
                "positives": int(s.label.sum()),
                "decoder": scores(probabilities(decoder, s) > threshold, s),
                "cloud_boxes": scores(box_overlap(s), s),
            }
            for name, s in val.items()
        },
    }
    return decoder, report


_FIELDS = ("z", "shape", "low", "high", "placed", "pairs", "label")


def _with_threshold(decoder: InterpenetrationDecoder, threshold: float) -> InterpenetrationDecoder:
    """The same weights under a config that records `threshold`."""
    config = InterpenetrationConfig(decoder.config.latent_dim, decoder.config.hidden, threshold)
    tuned = InterpenetrationDecoder(config)
    tuned.load_state_dict(decoder.state_dict())
    return tuned.eval()
