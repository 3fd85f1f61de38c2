"""Relation decoder D_r (unary, spatial, feasibility heads) and pose decoder D_p.

Outputs follow the order of `p2p_tamp.vocabulary`, so an index means the same predicate everywhere,
and the `Relations` record lets later stages address them by predicate name.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.vocabulary import (
    FEASIBILITY_PREDICATES,
    PREDICATES,
    SPATIAL_PREDICATES,
    UNARY_PREDICATES,
)


@dataclass(frozen=True)
class Relations:
    """Decoded predicate probabilities for a batch of scenes.

    unary: (K, M, len(UNARY_PREDICATES)); spatial: (K, M, M, len(SPATIAL_PREDICATES));
    feasibility: (K, M, M, len(FEASIBILITY_PREDICATES)). Binary entries [k, a, b] read pred(a, b).
    Entries involving absent objects, and the diagonal a == b, carry no meaning.
    """

    unary: Tensor
    spatial: Tensor
    feasibility: Tensor

    def get(self, name: str, a: int, b: int | None = None) -> Tensor:
        """Probability of pred(a) or pred(a, b) for every scene: (K,)."""
        if name in UNARY_PREDICATES:
            if b is not None:
                raise ValueError(f"{name!r} is unary; call get({name!r}, a)")
            return self.unary[:, a, UNARY_PREDICATES.index(name)]
        if b is None:
            raise ValueError(f"{name!r} is binary; call get({name!r}, a, b)")
        if name in SPATIAL_PREDICATES:
            return self.spatial[:, a, b, SPATIAL_PREDICATES.index(name)]
        if name in FEASIBILITY_PREDICATES:
            return self.feasibility[:, a, b, FEASIBILITY_PREDICATES.index(name)]
        raise ValueError(f"unknown predicate {name!r}; known: {', '.join(PREDICATES)}")


@dataclass(frozen=True)
class RelationLogits:
    """Pre-sigmoid relation decoder outputs, same shapes as `Relations` (used by the losses)."""

    unary: Tensor
    spatial: Tensor
    feasibility: Tensor

    def probabilities(self) -> Relations:
        return Relations(
            unary=torch.sigmoid(self.unary),
            spatial=torch.sigmoid(self.spatial),
            feasibility=torch.sigmoid(self.feasibility),
        )


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers with ReLU between them (none after the last)."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class PairMLP(nn.Module):
    """MLP over ordered pairs: (K, M, D) -> (K, M, M, out) on input z_a ⊕ z_b.

    The first layer on the concatenation is split into W_a z_a + W_b z_b, computed per object and
    broadcast over pairs, so the (K, M, M, 2D) concatenation is never materialised.
    """

    def __init__(self, in_dim: int, hidden: int, depth: int, out_dim: int) -> None:
        super().__init__()
        self.first = nn.Linear(2 * in_dim, hidden)
        self.rest = mlp([hidden] * depth + [out_dim])
        self.in_dim = in_dim

    def forward(self, z: Tensor) -> Tensor:
        weight_a, weight_b = (
            self.first.weight[:, : self.in_dim],
            self.first.weight[:, self.in_dim :],
        )
        left = z @ weight_a.t() + self.first.bias  # (K, M, H), role a
        right = z @ weight_b.t()  # (K, M, H), role b
        hidden = torch.relu(left.unsqueeze(2) + right.unsqueeze(1))
        return self.rest(hidden)


class RelationDecoder(nn.Module):
    """D_r: z (K, M, latent_dim) -> RelationLogits.

    Unary head latent→64→3; spatial and feasibility heads 2·latent→64→64→{9, 2} on z_a ⊕ z_b.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        d, h = config.latent_dim, config.decoder_hidden
        self.unary = mlp([d, h, len(UNARY_PREDICATES)])
        self.spatial = PairMLP(d, h, 2, len(SPATIAL_PREDICATES))
        self.feasibility = PairMLP(d, h, 2, len(FEASIBILITY_PREDICATES))

    def forward(self, z: Tensor) -> RelationLogits:
        return RelationLogits(
            unary=self.unary(z), spatial=self.spatial(z), feasibility=self.feasibility(z)
        )


class PoseDecoder(nn.Module):
    """D_p: δz (K, M, latent_dim) -> δp (K, M, pose_dim): xy displacement, world frame, metres."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.net = mlp([config.latent_dim, config.decoder_hidden, config.pose_dim])

    def forward(self, dz: Tensor) -> Tensor:
        return self.net(dz)
