"""Training losses of the paper's appendix: L = L_cp + L_pos + L_reg + L_fp.

- L_cp: BCE of D_r(z_t) vs r_t plus D_r(z_{t+1}) vs r_{t+1}, z from encoding the observed clouds.
- L_pos: a·sqrt(b·L1(δp, p_{t+1} − p_t)) on xy, a = 5, b = 12. We use the mean absolute error
  inside the root, as the authors' release does (the paper writes a norm); the mean keeps the
  term's scale independent of how many objects a scene has.
- L_reg: mean squared error between z'_{t+1} (from the dynamics) and z_{t+1} = E(o_{t+1}). The
  target is not detached by default, as in the paper's end-to-end training: the encoder is pulled
  towards latents the dynamics can predict, while L_cp keeps them informative. `detach_target`
  turns that off.
- L_fp: BCE of D_r(z'_{t+1}) vs r_{t+1}. `moved_pair_weight` (default 1, the paper's plain mean)
  weighs the moved object's relations (its unary predicates and every pair it is in) that many
  times over the others': they are the few entries the dynamics must change, the rest mostly stay.

Every term averages over real entries only: present objects, and ordered pairs of distinct present
objects for binary predicates. BCE terms sum the unary, spatial and feasibility heads' means.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor

from p2p_tamp.model.decoders import RelationLogits
from p2p_tamp.model.metrics import pair_mask
from p2p_tamp.model.rd_model import RDModel, StepOutput, action_input
from p2p_tamp.training.batch import TransitionBatch


@dataclass(frozen=True)
class LossConfig:
    """Weights and constants of the four loss terms."""

    pos_scale: float = 5.0  # a
    pos_inner: float = 12.0  # b
    cp_weight: float = 1.0
    pos_weight: float = 1.0
    reg_weight: float = 1.0
    fp_weight: float = 1.0
    moved_pair_weight: float = 1.0
    detach_target: bool = False
    sqrt_eps: float = 1e-8  # keeps the gradient of sqrt finite at zero error

    def __post_init__(self) -> None:
        if not self.moved_pair_weight > 0:
            raise ValueError(f"moved_pair_weight: must be positive, got {self.moved_pair_weight}")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LossConfig:
        return cls(**data)


@dataclass(frozen=True)
class LossTerms:
    """Scalar loss tensors; `total` is the weighted sum that training minimises."""

    total: Tensor
    cp: Tensor
    pos: Tensor
    reg: Tensor
    fp: Tensor

    def as_floats(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name).detach()) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class ForwardPass:
    """Everything one training forward pass computes, for losses and metrics.

    z_t, z_t1: (B, M, D) encoded latents; step: the dynamics step from z_t; logits for D_r at z_t,
    z_{t+1} (encoded) and z'_{t+1} (predicted).
    """

    z_t: Tensor
    z_t1: Tensor
    step: StepOutput
    logits_t: RelationLogits
    logits_t1: RelationLogits
    logits_pred: RelationLogits


def _masked_bce(logits: Tensor, labels: Tensor, weight: Tensor) -> Tensor:
    """Weighted mean BCE; weight (logits.shape[:-1]), bool or float, 0 for entries that do not
    count. 0 when nothing counts."""
    per_entry = F.binary_cross_entropy_with_logits(logits, labels, reduction="none")
    w = weight.unsqueeze(-1).to(per_entry.dtype).expand_as(per_entry)
    return (per_entry * w).sum() / w.sum().clamp_min(1.0)


def relation_bce(
    logits: RelationLogits,
    unary: Tensor,
    spatial: Tensor,
    feasibility: Tensor,
    mask: Tensor,
    moved: Tensor | None = None,
    moved_weight: float = 1.0,
) -> Tensor:
    """Sum over the three heads of the masked mean BCE. With moved (B,) long object indices, the
    moved object's entries (its unary row and the pairs it is in) weigh moved_weight each."""
    pairs = pair_mask(mask)
    objects: Tensor = mask
    if moved is not None and moved_weight != 1.0:
        is_moved = torch.zeros_like(mask)
        is_moved[torch.arange(mask.shape[0], device=mask.device), moved] = True
        extra = moved_weight - 1.0
        objects = mask + extra * (is_moved & mask)
        pairs = pairs + extra * ((is_moved.unsqueeze(2) | is_moved.unsqueeze(1)) & pairs)
    return (
        _masked_bce(logits.unary, unary, objects)
        + _masked_bce(logits.spatial, spatial, pairs)
        + _masked_bce(logits.feasibility, feasibility, pairs)
    )


def forward_pass(
    model: RDModel,
    batch: TransitionBatch,
    slots: Tensor | None = None,
    features: tuple[Tensor, Tensor] | None = None,
) -> ForwardPass:
    """Encode o_t and o_{t+1} (one encoder call), step the dynamics, decode all three latents.

    features: the encoder's output for o_t and o_{t+1}, (B, M, feature_dim) each, when it is
    already known (a frozen encoder, see `trainer.encode_dataset`); the clouds are then not
    encoded.
    """
    b = batch.mask.shape[0]
    both_mask = torch.cat([batch.mask, batch.mask])
    both_slots = None if slots is None else torch.cat([slots, slots])
    if features is None:
        both_points = torch.cat([batch.points_t, batch.points_t1])
        z_both = model.encode(both_points, both_mask, both_slots)
    else:
        z_both = model.attach_slots(torch.cat(features), both_mask, both_slots)
    z_t, z_t1 = z_both[:b], z_both[b:]
    params = action_input(model, batch.points_t, batch.primitive, batch.moved, batch.params)
    step = model.step(z_t, batch.mask, batch.primitive, batch.moved, batch.surface, params, slots)
    logits_both = model.decode_logits(z_both)
    logits_t = RelationLogits(*(getattr(logits_both, f)[:b] for f in _LOGIT_FIELDS))
    logits_t1 = RelationLogits(*(getattr(logits_both, f)[b:] for f in _LOGIT_FIELDS))
    return ForwardPass(
        z_t=z_t,
        z_t1=z_t1,
        step=step,
        logits_t=logits_t,
        logits_t1=logits_t1,
        logits_pred=model.decode_logits(step.z_next),
    )


_LOGIT_FIELDS = ("unary", "spatial", "feasibility")


def compute_losses(
    model: RDModel,
    batch: TransitionBatch,
    config: LossConfig,
    slots: Tensor | None = None,
    features: tuple[Tensor, Tensor] | None = None,
) -> tuple[LossTerms, ForwardPass]:
    """All four terms for a batch; slots (B, M) long are the (possibly shuffled) slot ids;
    features as in `forward_pass`."""
    out = forward_pass(model, batch, slots, features)
    return loss_terms(out, batch, config), out


def loss_terms(out: ForwardPass, batch: TransitionBatch, config: LossConfig) -> LossTerms:
    """L_cp, L_pos, L_reg, L_fp from a forward pass (see module docstring)."""
    mask = batch.mask
    cp = relation_bce(
        out.logits_t, batch.unary_t, batch.spatial_t, batch.feasibility_t, mask
    ) + relation_bce(out.logits_t1, batch.unary_t1, batch.spatial_t1, batch.feasibility_t1, mask)
    fp = relation_bce(
        out.logits_pred,
        batch.unary_t1,
        batch.spatial_t1,
        batch.feasibility_t1,
        mask,
        batch.moved,
        config.moved_pair_weight,
    )
    pose_dim = out.step.dp.shape[-1]
    target_dp = (batch.positions_t1 - batch.positions_t)[..., :pose_dim]
    object_weight = mask.unsqueeze(-1).to(target_dp.dtype)
    entries = (object_weight.sum() * pose_dim).clamp_min(1.0)
    l1 = ((out.step.dp - target_dp).abs() * object_weight).sum() / entries
    pos = config.pos_scale * torch.sqrt(config.pos_inner * l1 + config.sqrt_eps)
    target_z = out.z_t1.detach() if config.detach_target else out.z_t1
    latent_entries = (object_weight.sum() * target_z.shape[-1]).clamp_min(1.0)
    reg = (((out.step.z_next - target_z) ** 2) * object_weight).sum() / latent_entries
    total = (
        config.cp_weight * cp
        + config.pos_weight * pos
        + config.reg_weight * reg
        + config.fp_weight * fp
    )
    return LossTerms(total=total, cp=cp, pos=pos, reg=reg, fp=fp)
