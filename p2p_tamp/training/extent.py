"""Training the extent decoder D_b (p2p_tamp.model.extent) on a frozen checkpoint's encoder.

Every movable object's cloud at t and at t+1 of the given transition datasets is one sample:
the encoder's features P^i (computed once, the encoder frozen), the cloud, and the simulator's
exact AABB (`boxes_t`, `boxes_t1`; datasets made before 2026-12-24 lack them). The loss is the
smooth-L1 distance of the six corner coordinates (m).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch
from torch import Tensor

from p2p_tamp.data.shards import ShardError, read_dataset
from p2p_tamp.model.extent import ExtentConfig, ExtentDecoder
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.progress import ProgressBar
from p2p_tamp.training.heads import HeadTrainConfig, fit
from p2p_tamp.vocabulary import UNARY_PREDICATES

_MOVABLE = UNARY_PREDICATES.index("movable")


@dataclass(frozen=True)
class ExtentSamples:
    """O movable objects' clouds: features (O, feature_dim), points (O, P, 3), true AABB
    corners low, high (O, 3); world frame, metres."""

    features: Tensor
    points: Tensor
    low: Tensor
    high: Tensor

    def __len__(self) -> int:
        return len(self.points)


def extent_samples(
    model: RDModel, directories: Sequence[str | Path], stream: TextIO | None = None
) -> ExtentSamples:
    """Every movable object's cloud at t and t+1 in `directories`, encoded by `model`."""
    sets = []
    for directory in directories:
        manifest, arrays = read_dataset(directory)
        if manifest.kind != "transitions" or "boxes_t" not in arrays:
            raise ShardError(
                f"{directory}: the extent decoder needs single-step transitions with exact boxes "
                "(boxes_t; p2p generate has written them since 2026-12-24)"
            )
        sets.append(arrays)
    return encode_samples(model, sets, stream)


def encode_samples(
    model: RDModel, sets: Sequence[Mapping[str, np.ndarray]], stream: TextIO | None = None
) -> ExtentSamples:
    """Every movable object's cloud at t and t+1 in transition arrays (the shards' keys, with
    `boxes_t` and `boxes_t1`), encoded by `model`."""
    points, low, high = [], [], []
    for arrays in sets:
        for when in ("t", "t1"):
            rows = arrays["mask"] & (arrays[f"unary_{when}"][..., _MOVABLE] > 0.5)
            points.append(arrays[f"points_{when}"][rows])
            boxes = arrays[f"boxes_{when}"][rows]
            low.append(boxes[:, 0])
            high.append(boxes[:, 1])
    clouds = torch.from_numpy(np.concatenate(points))
    features = torch.zeros(len(clouds), model.config.feature_dim)
    chunk = 512
    progress = ProgressBar(math.ceil(len(clouds) / chunk), "encoding clouds", stream)
    with torch.inference_mode():
        for i in range(0, len(clouds), chunk):
            features[i : i + chunk] = model.encode_clouds(clouds[i : i + chunk])
            progress.update(i // chunk + 1)
    as_tensor = [torch.from_numpy(np.concatenate(v)) for v in (low, high)]
    return ExtentSamples(features, clouds, *as_tensor)


def corner_errors(decoder: ExtentDecoder | None, samples: ExtentSamples) -> Tensor:
    """(O,) mean absolute corner error (m) of the decoder's boxes, or of the clouds' own boxes
    when `decoder` is None."""
    with torch.inference_mode():
        if decoder is None:
            low, high = samples.points.amin(1), samples.points.amax(1)
        else:
            low, high = decoder(samples.features, samples.points)
    return torch.cat([low - samples.low, high - samples.high], -1).abs().mean(-1)


def _loss(decoder: ExtentDecoder, samples: ExtentSamples, rows: Tensor) -> Tensor:
    low, high = decoder(samples.features[rows], samples.points[rows])
    predicted = torch.cat([low, high], -1)
    true = torch.cat([samples.low[rows], samples.high[rows]], -1)
    return torch.nn.functional.smooth_l1_loss(predicted, true, beta=0.01)


def train_extent(
    feature_dim: int,
    train: ExtentSamples,
    val: dict[str, ExtentSamples],
    config: HeadTrainConfig,
    stream: TextIO | None = None,
) -> tuple[ExtentDecoder, dict[str, Any]]:
    """Adam with a cosine-annealed learning rate; returns the decoder and a report: per
    validation set, the median and 90th-percentile corner error (cm) of the clouds' boxes and
    of the decoder's."""
    decoder, history, seconds = fit(
        lambda: ExtentDecoder(ExtentConfig(feature_dim, config.hidden)),
        lambda d, rows: _loss(d, train, rows),
        len(train),
        config,
        "extent decoder",
        stream,
    )
    report: dict[str, Any] = {
        "samples": len(train),
        "seconds": round(seconds, 1),
        "loss": history,
        "median_corner_error_cm": {
            name: {
                "cloud": round(float(corner_errors(None, s).median()) * 100, 3),
                "decoder": round(float(corner_errors(decoder, s).median()) * 100, 3),
                "objects": len(s),
            }
            for name, s in val.items()
        },
        "p90_corner_error_cm": {
            name: {
                "cloud": round(float(corner_errors(None, s).quantile(0.9)) * 100, 3),
                "decoder": round(float(corner_errors(decoder, s).quantile(0.9)) * 100, 3),
            }
            for name, s in val.items()
        },
    }
    return decoder, report
