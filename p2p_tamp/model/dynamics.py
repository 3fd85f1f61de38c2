"""Dynamics models T: (z_t, action) -> δz_t (delta dynamics) or z_{t+1} (absolute dynamics).

Variants live in one registry filled by `@register_dynamics`:

- ``delta``: Points2Plans. One transformer per primitive over M object tokens plus two action
  tokens a^m = I_m ⊕ MLP_si(a), a^p = I_p ⊕ MLP_si(a); outputs δz for the M objects.
- ``absolute``: the same network predicting z_{t+1} (Points2Plans−Delta ablation).
- ``erd``: eRDTransformer form: a shared object transformer first, then a per-primitive
  transformer with a single action token, absolute state.
- ``pairwise``: a per-primitive MLP over ordered object pairs instead of a transformer, absolute.

Transformers are pre-norm and contribute their residual update T(x) − x on the object tokens
(``ModelConfig.pre_norm``): δz for ``delta``, z_{t+1} for ``absolute`` and ``erd``, so the delta and
absolute variants differ only in what that output means.

All share one call signature, batched over K scenes with mixed primitives (grouped internally):

    forward(z (K, M, D), mask (K, M) bool, primitive (K,) long, moved (K,) long,
            surface (K,) long (−1 = none), params (K, MAX_PARAMETERS) float,
            identity (K, M, slot_dim)) -> (K, M, D)

`moved` / `surface` index the object axis M; `identity` holds each object's slot embedding I_i,
passed explicitly so action tokens stay exact even after the latent has drifted in a rollout.
Outputs for absent objects are zero.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import torch
from torch import Tensor, nn

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.decoders import mlp
from p2p_tamp.registry import Registry
from p2p_tamp.vocabulary import MAX_PARAMETERS, PRIMITIVE_PARAMETERS, PRIMITIVES

DYNAMICS: Registry[type[Dynamics]] = Registry("dynamics variant")


def register_dynamics(name: str) -> Callable[[type[Dynamics]], type[Dynamics]]:
    """Class decorator adding a dynamics variant to the registry under `name`."""

    def add(cls: type[Dynamics]) -> type[Dynamics]:
        DYNAMICS.add(name, cls)
        cls.variant = name
        return cls

    return add


def dynamics_variants() -> tuple[str, ...]:
    """Names of all registered dynamics variants."""
    return DYNAMICS.names()


def build_dynamics(name: str, config: ModelConfig) -> Dynamics:
    """Instantiate a registered variant; an unknown name lists the known ones."""
    return DYNAMICS.get(name)(config)


class ActionEncoder(nn.Module):
    """MLP_si for every primitive: its own parameters (n_si) -> hidden -> out."""

    def __init__(self, hidden: int, out: int) -> None:
        super().__init__()
        self.nets = nn.ModuleList(
            mlp([len(PRIMITIVE_PARAMETERS[name]), hidden, out]) for name in PRIMITIVES
        )

    def forward(self, primitive: int, params: Tensor) -> Tensor:
        """params (k, MAX_PARAMETERS), padded -> (k, out) using only this primitive's columns."""
        count = len(PRIMITIVE_PARAMETERS[PRIMITIVES[primitive]])
        return self.nets[primitive](params[:, :count])


def _pick(values: Tensor, index: Tensor) -> Tensor:
    """values (k, M, C), index (k,) with −1 = none -> (k, C), zeros where index is −1."""
    rows = torch.arange(values.shape[0], device=values.device)
    picked = values[rows, index.clamp_min(0)]
    return picked * (index >= 0).unsqueeze(-1).to(values.dtype)


def _transformer(config: ModelConfig, layers: int) -> nn.TransformerEncoder:
    layer = nn.TransformerEncoderLayer(
        d_model=config.latent_dim,
        nhead=config.transformer_heads,
        dim_feedforward=config.transformer_ff,
        dropout=config.dropout,
        batch_first=True,
        norm_first=config.pre_norm,
    )
    # No nested tensors: outputs keep the padded (k, tokens, D) layout at every position.
    return nn.TransformerEncoder(layer, num_layers=layers, enable_nested_tensor=False)


class Dynamics(nn.Module):
    """Base class: validates inputs, groups the batch by primitive, zeroes absent objects."""

    variant: ClassVar[str] = ""
    #: True: forward returns δz and z_{t+1} = z_t + δz. False: forward returns z_{t+1}.
    predicts_delta: ClassVar[bool] = False

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = config

    def forward(
        self,
        z: Tensor,
        mask: Tensor,
        primitive: Tensor,
        moved: Tensor,
        surface: Tensor,
        params: Tensor,
        identity: Tensor,
    ) -> Tensor:
        k, m, d = z.shape
        expected = {
            "mask": (mask, (k, m)),
            "primitive": (primitive, (k,)),
            "moved": (moved, (k,)),
            "surface": (surface, (k,)),
            "params": (params, (k, MAX_PARAMETERS)),
            "identity": (identity, (k, m, self.config.slot_dim)),
        }
        for name, (tensor, shape) in expected.items():
            if tuple(tensor.shape) != shape:
                raise ValueError(f"{name} must have shape {shape}, got {tuple(tensor.shape)}")
        if d != self.config.latent_dim:
            raise ValueError(f"z last dim must be {self.config.latent_dim}, got {d}")
        if k == 0:
            return z.new_zeros(z.shape)
        if bool(((moved < 0) | (moved >= m)).any()) or bool(
            ((surface < -1) | (surface >= m)).any()
        ):
            raise ValueError(f"moved must be in [0, {m}) and surface in [-1, {m})")
        present = primitive.unique().tolist()
        if any(p < 0 or p >= len(PRIMITIVES) for p in present):
            raise ValueError(f"primitive indices must be in [0, {len(PRIMITIVES)})")
        if len(present) == 1:  # common case in planning: one primitive for the whole population
            out = self._forward_primitive(present[0], z, mask, moved, surface, params, identity)
        else:
            out = z.new_zeros(z.shape)
            for p in present:
                rows = (primitive == p).nonzero().squeeze(1)
                out[rows] = self._forward_primitive(
                    p, z[rows], mask[rows], moved[rows], surface[rows], params[rows], identity[rows]
                )
        return out * mask.unsqueeze(-1).to(out.dtype)

    def _forward_primitive(
        self,
        primitive: int,
        z: Tensor,
        mask: Tensor,
        moved: Tensor,
        surface: Tensor,
        params: Tensor,
        identity: Tensor,
    ) -> Tensor:
        """Same shapes as forward, for a batch that shares one primitive."""
        raise NotImplementedError


class _PerPrimitiveTransformers(Dynamics):
    """Dynamics with one transformer T_si and one action encoder MLP_si per primitive."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__(config)
        self.action_encoder = ActionEncoder(config.action_hidden, config.feature_dim)
        self.transformers = nn.ModuleList(
            _transformer(config, config.transformer_layers) for _ in PRIMITIVES
        )

    def _object_outputs(self, primitive: int, tokens: Tensor, padding: Tensor, m: int) -> Tensor:
        """T_si over tokens (k, M + A, D) -> (k, M, D) for the object tokens (action tokens are
        dropped): the residual update T(x) − x with pre-norm, the layer output with post-norm."""
        out: Tensor = self.transformers[primitive](tokens, src_key_padding_mask=padding)
        if self.config.pre_norm:
            return out[:, :m] - tokens[:, :m]
        return out[:, :m]


class _TwoTokenTransformer(_PerPrimitiveTransformers):
    """Points2Plans dynamics body: per-primitive transformer over M + 2 tokens."""

    def _forward_primitive(
        self,
        primitive: int,
        z: Tensor,
        mask: Tensor,
        moved: Tensor,
        surface: Tensor,
        params: Tensor,
        identity: Tensor,
    ) -> Tensor:
        encoded = self.action_encoder(primitive, params)
        a_moved = torch.cat([_pick(identity, moved), encoded], -1)
        a_surface = torch.cat([_pick(identity, surface), encoded], -1)  # zero I_p when no surface
        tokens = torch.cat([z, a_moved.unsqueeze(1), a_surface.unsqueeze(1)], 1)
        padding = torch.cat([~mask, mask.new_zeros(mask.shape[0], 2)], 1)
        return self._object_outputs(primitive, tokens, padding, z.shape[1])


@register_dynamics("delta")
class DeltaDynamics(_TwoTokenTransformer):
    """Points2Plans delta dynamics: δz_t = T_si(z_t, a^m, a^p)."""

    predicts_delta = True


@register_dynamics("absolute")
class AbsoluteDynamics(_TwoTokenTransformer):
    """Points2Plans−Delta: the same network predicting z_{t+1} directly."""

    predicts_delta = False


@register_dynamics("erd")
class ERDDynamics(_PerPrimitiveTransformers):
    """eRDTransformer-style: object transformer, then T_si over M + 1 tokens, absolute state.

    The single action token is (I_m + I_p) ⊕ MLP_si(a): one token as in eRDTransformer, while the
    surface identity (which fixes the placement height) still reaches the model.
    """

    predicts_delta = False

    def __init__(self, config: ModelConfig) -> None:
        super().__init__(config)
        self.object_transformer = _transformer(config, config.erd_object_layers)

    def _forward_primitive(
        self,
        primitive: int,
        z: Tensor,
        mask: Tensor,
        moved: Tensor,
        surface: Tensor,
        params: Tensor,
        identity: Tensor,
    ) -> Tensor:
        if len(z) > 1 and bool((z == z[:1]).all()) and bool((mask == mask[:1]).all()):
            # One state for every candidate (a CEM population's first step): the object
            # transformer, which sees no action, gives every row the same output.
            objects = self.object_transformer(z[:1], src_key_padding_mask=~mask[:1])
            objects = objects.expand_as(z)
        else:
            objects = self.object_transformer(z, src_key_padding_mask=~mask)
        token = torch.cat(
            [
                _pick(identity, moved) + _pick(identity, surface),
                self.action_encoder(primitive, params),
            ],
            -1,
        )
        tokens = torch.cat([objects, token.unsqueeze(1)], 1)
        padding = torch.cat([~mask, mask.new_zeros(mask.shape[0], 1)], 1)
        return self._object_outputs(primitive, tokens, padding, z.shape[1])


class _PairwiseNet(nn.Module):
    """Edge MLP on (z_i, z_j, action), masked mean over j ≠ i, node MLP on (z_i, mean, action)."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        d, h = config.latent_dim, config.pairwise_hidden
        action_dim = 2 * config.latent_dim  # a^m ⊕ a^p
        self.edge_i = nn.Linear(d, h)
        self.edge_j = nn.Linear(d, h, bias=False)
        self.edge_a = nn.Linear(action_dim, h, bias=False)
        self.edge_out = mlp([h, h, h])
        self.node = mlp([d + h + action_dim, h, d])

    def forward(self, z: Tensor, mask: Tensor, action: Tensor) -> Tensor:
        k, m, _ = z.shape
        a = self.edge_a(action).unsqueeze(1).unsqueeze(1)
        edge = torch.relu(self.edge_i(z).unsqueeze(2) + self.edge_j(z).unsqueeze(1) + a)
        edge = torch.relu(self.edge_out(edge))  # (k, M_i, M_j, H)
        eye = torch.eye(m, dtype=torch.bool, device=z.device)
        weight = (mask.unsqueeze(1) & ~eye).to(z.dtype)  # over j, excluding i itself
        mean = (edge * weight.unsqueeze(-1)).sum(2) / weight.sum(2, keepdim=True).clamp_min(1.0)
        return self.node(torch.cat([z, mean, action.unsqueeze(1).expand(k, m, -1)], -1))


@register_dynamics("pairwise")
class PairwiseDynamics(Dynamics):
    """Per-primitive MLP over object pairs (no attention), absolute state."""

    predicts_delta = False

    def __init__(self, config: ModelConfig) -> None:
        super().__init__(config)
        self.action_encoder = ActionEncoder(config.action_hidden, config.feature_dim)
        self.nets = nn.ModuleList(_PairwiseNet(config) for _ in PRIMITIVES)

    def _forward_primitive(
        self,
        primitive: int,
        z: Tensor,
        mask: Tensor,
        moved: Tensor,
        surface: Tensor,
        params: Tensor,
        identity: Tensor,
    ) -> Tensor:
        encoded = self.action_encoder(primitive, params)
        action = torch.cat([_pick(identity, moved), encoded, _pick(identity, surface), encoded], -1)
        out: Tensor = self.nets[primitive](z, mask, action)
        return out
