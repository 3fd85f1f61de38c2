"""Architecture sizes of the relational dynamics (RD) model, in one frozen record.

Defaults follow the paper's appendix ("Neural Network Implementation Details") and the authors'
release; nothing in `p2p_tamp.model` hard-codes a size, it all comes from `ModelConfig`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from p2p_tamp import vocabulary


@dataclass(frozen=True)
class SetAbstractionConfig:
    """One PointConv set-abstraction layer.

    npoint: number of centres (None = group-all: one centre at the world origin, all points).
    nsample: neighbours per centre (ignored for group-all). bandwidth: Gaussian kernel width (m) of
    the inverse-density estimate. out_channels: feature width after the layer.
    """

    npoint: int | None
    nsample: int
    bandwidth: float
    out_channels: int


def _default_set_abstraction() -> tuple[SetAbstractionConfig, ...]:
    return (
        SetAbstractionConfig(npoint=128, nsample=8, bandwidth=0.1, out_channels=32),
        SetAbstractionConfig(npoint=64, nsample=16, bandwidth=0.2, out_channels=64),
        SetAbstractionConfig(npoint=None, nsample=0, bandwidth=0.4, out_channels=128),
    )


@dataclass(frozen=True)
class ModelConfig:
    """All sizes of encoder, dynamics and decoders.

    latent_dim = feature_dim + slot_dim: z^i = PointConv(o^i) ⊕ Emb_slot(i).
    """

    max_objects: int = vocabulary.MAX_OBJECTS
    points_per_object: int = vocabulary.POINTS_PER_OBJECT
    set_abstraction: tuple[SetAbstractionConfig, ...] = field(
        default_factory=_default_set_abstraction
    )
    weightnet_hidden: tuple[int, ...] = (8, 8)
    weightnet_out: int = 16
    densitynet_hidden: tuple[int, ...] = (16, 8)
    norm_groups: int = 8
    slot_dim: int = 128
    # Dynamics (per-primitive transformer).
    transformer_layers: int = 2
    transformer_heads: int = 2
    # The paper gives no feed-forward width; the authors' code uses PyTorch's default 2048. We use
    # 1024 so all four shipped variants fit the 40 MB checkpoint budget (2048: 39.9 MB in int8).
    transformer_ff: int = 1024
    # No dropout (PyTorch's default is 0.1): it drops the attention that carries the action to the
    # moved object, which blurs δp. Fine-tuning the dropout-0.1 delta model 400 steps without it
    # took the validation moved-object median pose error from 3.1 to 0.6 cm (0.1 kept: 3.1).
    dropout: float = 0.0
    # Pre-norm transformers whose result is their residual update T(x) − x on the object tokens.
    # PyTorch's default post-norm layer ends in a LayerNorm, so every output token has the same
    # norm: a delta model then cannot say "this object does not change" (measured: |δz| 14.8 for
    # moved and static objects alike, true 4.5 vs 0.26). The paper does not say which it used.
    pre_norm: bool = True
    action_hidden: int = 128
    # eRDTransformer baseline: object transformer before the dynamics.
    erd_object_layers: int = 2
    # Pairwise-MLP baseline width.
    pairwise_hidden: int = 256
    # Decoders.
    decoder_hidden: int = 64
    pose_dim: int = 2
    # Give the dynamics pick-and-place / pick-and-toss targets relative to the moved object's cloud
    # centre (δx, δy), as the authors' code embeds (dx, dy), instead of world coordinates.
    relative_actions: bool = True

    def __post_init__(self) -> None:
        if not self.set_abstraction:
            raise ValueError("ModelConfig.set_abstraction needs at least one layer")
        if self.set_abstraction[-1].npoint is not None or any(
            layer.npoint is None for layer in self.set_abstraction[:-1]
        ):
            raise ValueError(
                "the last set-abstraction layer, and only it, must be group-all (npoint=None)"
            )
        for layer in self.set_abstraction:
            if layer.out_channels % self.norm_groups:
                raise ValueError(
                    f"out_channels {layer.out_channels} not divisible by norm_groups "
                    f"{self.norm_groups}"
                )
        if len(self.weightnet_hidden) != len(self.densitynet_hidden):
            # The encoder evaluates the two as one block-diagonal MLP, layer by layer.
            raise ValueError(
                "weightnet_hidden and densitynet_hidden must have the same number of layers, got "
                f"{self.weightnet_hidden} and {self.densitynet_hidden}"
            )
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"dropout: must be in [0, 1), got {self.dropout}")
        if self.latent_dim % self.transformer_heads:
            raise ValueError("latent_dim must be divisible by transformer_heads")

    @classmethod
    def small(cls) -> ModelConfig:
        """A tiny configuration with the same structure, for fast tests and smoke runs."""
        return cls(
            set_abstraction=(
                SetAbstractionConfig(npoint=32, nsample=8, bandwidth=0.1, out_channels=8),
                SetAbstractionConfig(npoint=16, nsample=8, bandwidth=0.2, out_channels=16),
                SetAbstractionConfig(npoint=None, nsample=0, bandwidth=0.4, out_channels=32),
            ),
            norm_groups=4,
            slot_dim=32,
            transformer_ff=64,
            dropout=0.0,
            action_hidden=32,
            erd_object_layers=1,
            pairwise_hidden=32,
            decoder_hidden=16,
        )

    @property
    def feature_dim(self) -> int:
        """Width of the per-object PointConv feature P^i."""
        return self.set_abstraction[-1].out_channels

    @property
    def latent_dim(self) -> int:
        """Width of one object's latent z^i."""
        return self.feature_dim + self.slot_dim

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ModelConfig:
        """Inverse of to_dict; unknown or missing keys are an error naming them."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"unknown ModelConfig keys: {', '.join(unknown)}")
        missing = sorted(names - set(data))
        if missing:
            raise ValueError(f"missing ModelConfig keys: {', '.join(missing)}")
        values = dict(data)
        values["set_abstraction"] = tuple(
            SetAbstractionConfig(**layer) for layer in data["set_abstraction"]
        )
        for key in ("weightnet_hidden", "densitynet_hidden"):
            values[key] = tuple(data[key])
        return cls(**values)

    def differences(self, other: ModelConfig) -> list[str]:
        """Human-readable list of fields where `other` differs from self."""
        mine, theirs = self.to_dict(), other.to_dict()
        return [f"{k}: {mine[k]!r} != {theirs[k]!r}" for k in mine if mine[k] != theirs[k]]
