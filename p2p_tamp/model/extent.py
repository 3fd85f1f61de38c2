"""Extent decoder D_b: an object's axis-aligned box from its encoded cloud.

Not in the paper. A segmentation mask eroded or dilated by a few pixels changes a cloud's raw
extent by centimetres (a dilated mask takes in the table and the wall behind the object), and
the optimiser's footprints, clearances and surface fits are taken from extents. D_b reads the
encoder's features P^i of the cloud and the cloud's own box, mean and quantiles, and predicts
the object's exact world AABB, trained on clouds with masks as a segmenter gives them (exact, eroded, dilated) and
the simulator's AABBs. It is trained after the rest of the model, with the encoder frozen, and
stored beside the checkpoint (`EXTENT_FILE`), so a checkpoint without one is unchanged.

Frames: world, metres. The box is predicted relative to the cloud's bounding-box centre, so it
moves with the cloud when a rollout translates the cloud.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import torch
from torch import Tensor, nn

from p2p_tamp.model.checkpoint import (
    CheckpointError,
    load_tensors,
    read_side_config,
    save_side_decoder,
)
from p2p_tamp.model.decoders import mlp

EXTENT_FILE: Final = "extent.pt"
EXTENT_CONFIG: Final = "extent.json"
#: Quantiles of the cloud's points along each axis that the decoder reads: its tails show where
#: a dilated mask's stray points are, its body where the object is.
QUANTILES: Final = (0.1, 0.25, 0.75, 0.9)
#: Inputs besides the features: the cloud's half-extents, its mean's offset from its box centre
#: and the QUANTILES' offsets, per axis.
GEOMETRY_DIM: Final = 3 * (2 + len(QUANTILES))
#: Length scale (m) of the geometry inputs and the outputs, so that both are of order one.
SCALE: Final = 0.1
#: The smallest half-extent (m) predicted.
MIN_HALF: Final = 0.001
#: How far (m) a decoded box's side may lie from its cloud's and leave the cloud's standing
#: (`snap_to_cloud`), and how far outside the box a cloud's point may lie and still shape the
#: object's footprint (`optimise.problem.learned_extents`).
TRIM: Final = 0.005


@dataclass(frozen=True)
class ExtentConfig:
    """feature_dim: the encoder's P^i size (must match the checkpoint); hidden: layer widths."""

    feature_dim: int
    hidden: tuple[int, ...] = (128, 128)


def cloud_geometry(points: Tensor) -> tuple[Tensor, Tensor]:
    """Clouds (..., P, 3) -> their box centres (..., 3) and the decoder's geometry inputs
    (..., GEOMETRY_DIM): half-extents, then the offsets from the box centre of the mean and of
    the QUANTILES (a dilated cloud's background points pull its box one way, its mean less and
    its middle quantiles hardly at all)."""
    low, high = points.amin(-2), points.amax(-2)
    centre = (low + high) / 2
    q = torch.tensor(QUANTILES, dtype=points.dtype, device=points.device)
    quantiles = torch.quantile(points, q, dim=-2)  # (Q, ..., 3)
    offsets = (quantiles - centre).movedim(0, -2).flatten(-2)  # (..., Q·3)
    return centre, torch.cat([(high - low) / 2, points.mean(-2) - centre, offsets], -1)


def snap_to_cloud(
    low: Tensor, high: Tensor, cloud_low: Tensor, cloud_high: Tensor
) -> tuple[Tensor, Tensor]:
    """Decoded box corners (..., 3) with each side that lies within TRIM of its cloud's box
    (`cloud_low`, `cloud_high`, the same shape) put at the cloud's: an exact cloud is right to
    the millimetre, which tight packings need, and the decoder is not."""
    low = torch.where((low - cloud_low).abs() <= TRIM, cloud_low, low)
    high = torch.where((high - cloud_high).abs() <= TRIM, cloud_high, high)
    return low, high


class ExtentDecoder(nn.Module):
    """D_b: features (..., feature_dim) and clouds (..., P, 3) -> AABB corners low, high (..., 3).
    It predicts corrections to the cloud's own box (centre and half-extents) and starts as that
    box: its last layer is zero before training."""

    def __init__(self, config: ExtentConfig) -> None:
        super().__init__()
        self.config = config
        self.norm = nn.LayerNorm(config.feature_dim)
        self.net = mlp([config.feature_dim + GEOMETRY_DIM, *config.hidden, 6])
        last = self.net[-1]
        assert isinstance(last, nn.Linear)
        nn.init.zeros_(last.weight)
        nn.init.zeros_(last.bias)

    def forward(self, features: Tensor, points: Tensor) -> tuple[Tensor, Tensor]:
        centre, geometry = cloud_geometry(points)
        out = self.net(torch.cat([self.norm(features), geometry / SCALE], -1)) * SCALE
        middle = centre + out[..., :3]
        half = (geometry[..., :3] + out[..., 3:]).clamp(min=MIN_HALF)
        return middle - half, middle + half


def save_extent_decoder(
    decoder: ExtentDecoder, directory: str | Path, training: Mapping[str, Any]
) -> None:
    """Write EXTENT_FILE (float32 weights) and EXTENT_CONFIG (its config and `training`: how it
    was trained, its validation figures) into a checkpoint folder."""
    save_side_decoder(decoder, decoder.config, directory, (EXTENT_FILE, EXTENT_CONFIG), training)


def load_extent_decoder(directory: str | Path, feature_dim: int) -> ExtentDecoder:
    """The checkpoint folder's extent decoder in eval mode; CheckpointError when it has none or
    it was trained on another encoder size."""
    data = read_side_config(
        directory,
        EXTENT_CONFIG,
        f"extent decoder ({EXTENT_CONFIG}); train one with p2p train-extent --model {directory}, "
        "or plan with --extents cloud",
    )
    config = ExtentConfig(int(data["feature_dim"]), tuple(data["hidden"]))
    if config.feature_dim != feature_dim:
        raise CheckpointError(
            f"{Path(directory) / EXTENT_CONFIG}: trained on features of size "
            f"{config.feature_dim}, the checkpoint's encoder gives {feature_dim}"
        )
    decoder = ExtentDecoder(config)
    decoder.load_state_dict(load_tensors(Path(directory) / EXTENT_FILE))
    return decoder.eval()
