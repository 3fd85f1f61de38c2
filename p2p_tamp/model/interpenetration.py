"""Interpenetration decoder D_c: whether a placed object interpenetrates another, read from the
rollout's latents after the placement: the learned placement predicate of the paper's
constraint checker (Eq. 2), for `--constraints learned`.

The relation decoder's contact ("within 5 mm") says nothing of overlap: a placement snug
against its neighbour and one a centimetre into it read alike. D_c is taught what the
simulator knows: how deep the two objects overlap right after the placement's teleport, before
the physics pushes them apart (`p2p generate --probes`, `World.probe`). It reads the pair's
latents z^a ⊕ z^b after the step (for the hybrid rollout, the re-encoded translated clouds),
the two clouds' boxes after it and their shapes (`model.extent.cloud_geometry`: where a
dilated cloud's stray points are), and it is trained on masks as a segmenter gives them
(exact, eroded, dilated), with the rest of the model frozen; it is stored beside the
checkpoint (`INTERPENETRATION_FILE`), with the threshold calibrated on held-out probes.

Frames: world, metres.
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
from p2p_tamp.model.extent import GEOMETRY_DIM as SHAPE_DIM

INTERPENETRATION_FILE: Final = "interpenetration.pt"
INTERPENETRATION_CONFIG: Final = "interpenetration.json"
#: The pair's geometry inputs: both clouds' shapes (`cloud_geometry`, which does not change
#: when a cloud is translated), the offset between their box centres and the boxes' gap along
#: each axis (negative where they overlap).
GEOMETRY_DIM: Final = 2 * SHAPE_DIM + 6
#: Length scale (m) of the box inputs, so that they are of order one.
SCALE: Final = 0.1


@dataclass(frozen=True)
class InterpenetrationConfig:
    """latent_dim: the checkpoint's z size (must match it); hidden: layer widths; threshold:
    the probability above which a pair interpenetrates (calibrated on held-out probes)."""

    latent_dim: int
    hidden: tuple[int, ...] = (256, 128)
    threshold: float = 0.5


def pair_geometry(
    shape_a: Tensor, low_a: Tensor, high_a: Tensor, shape_b: Tensor, low_b: Tensor, high_b: Tensor
) -> Tensor:
    """Cloud a's shape (..., SHAPE_DIM) and box (..., 3) against clouds b's (..., M, SHAPE_DIM),
    (..., M, 3) -> (..., M, GEOMETRY_DIM), in SCALE units."""
    low_a, high_a = low_a.unsqueeze(-2), high_a.unsqueeze(-2)
    offset = (low_b + high_b) / 2 - (low_a + high_a) / 2
    gap = torch.maximum(low_b - high_a, low_a - high_b)
    shape_a = shape_a.unsqueeze(-2).expand_as(shape_b)
    return torch.cat([shape_a, shape_b, offset, gap], -1) / SCALE


def placed_boxes(
    low: Tensor, high: Tensor, moved: Tensor, placed: Tensor | int, xy: Tensor
) -> tuple[Tensor, Tensor]:
    """The clouds' boxes (K, M, 3) (or (M, 3) for all K) after a placement step, as the learned checker judges them:
    every cloud moved by the rollout's displacement `moved` (K, M, 3), except the placed one,
    whose box centre goes to the commanded `xy` (K, 2), where the robot puts the object (the
    rollout's prediction of it is centimetres off with noisy clouds), at the rollout's height."""
    low, high = low + moved, high + moved  # (M, 3) boxes broadcast over K
    k = torch.arange(len(low))
    shift = xy - (low[k, placed, :2] + high[k, placed, :2]) / 2
    low[k, placed, :2] += shift
    high[k, placed, :2] += shift
    return low, high


class InterpenetrationDecoder(nn.Module):
    """D_c: latents z_a (..., D) of the placed object and z_b (..., M, D) of the others, with
    their clouds' boxes after the step (`pair_geometry`) -> logits (..., M) that a overlaps b
    by more than the simulator's tolerance."""

    def __init__(self, config: InterpenetrationConfig) -> None:
        super().__init__()
        self.config = config
        self.norm = nn.LayerNorm(config.latent_dim)
        self.net = mlp([2 * config.latent_dim + GEOMETRY_DIM, *config.hidden, 1])

    def forward(self, z_a: Tensor, z_b: Tensor, geometry: Tensor) -> Tensor:
        a = self.norm(z_a).unsqueeze(-2).expand_as(z_b)
        logits: Tensor = self.net(torch.cat([a, self.norm(z_b), geometry], -1))
        return logits.squeeze(-1)

    def probability(
        self, z: Tensor, placed: int, shape: Tensor, low: Tensor, high: Tensor
    ) -> Tensor:
        """z (K, M, D) after the step, the clouds' shapes (M, SHAPE_DIM) and boxes low, high
        (K, M, 3) after it -> (K, M) probability that object `placed` interpenetrates each."""
        shape = shape.expand(len(z), *shape.shape)
        geometry = pair_geometry(
            shape[:, placed], low[:, placed], high[:, placed], shape, low, high
        )
        return torch.sigmoid(self(z[:, placed], z, geometry))


def save_interpenetration_decoder(
    decoder: InterpenetrationDecoder, directory: str | Path, training: Mapping[str, Any]
) -> None:
    """Write INTERPENETRATION_FILE (float32 weights) and INTERPENETRATION_CONFIG (its config
    with the threshold, and `training`: how it was trained, its held-out figures)."""
    files = (INTERPENETRATION_FILE, INTERPENETRATION_CONFIG)
    save_side_decoder(decoder, decoder.config, directory, files, training)


def load_interpenetration_decoder(
    directory: str | Path, latent_dim: int
) -> InterpenetrationDecoder:
    """The checkpoint folder's interpenetration decoder in eval mode; CheckpointError when it
    has none or it was trained on another latent size."""
    data = read_side_config(
        directory,
        INTERPENETRATION_CONFIG,
        f"interpenetration decoder ({INTERPENETRATION_CONFIG}), which --constraints learned "
        f"and both read; train one with p2p train-interpenetration --model {directory}",
    )
    config = InterpenetrationConfig(
        int(data["latent_dim"]), tuple(data["hidden"]), float(data["threshold"])
    )
    if config.latent_dim != latent_dim:
        raise CheckpointError(
            f"{Path(directory) / INTERPENETRATION_CONFIG}: trained on latents of size "
            f"{config.latent_dim}, the checkpoint's are {latent_dim}"
        )
    decoder = InterpenetrationDecoder(config)
    decoder.load_state_dict(load_tensors(Path(directory) / INTERPENETRATION_FILE))
    return decoder.eval()
