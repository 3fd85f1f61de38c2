"""Hybrid (Points2Plans) and latent-only rollouts of the relational dynamics model, batched.

hybrid: z_t = E(o_t); δz = T(z_t, ψ_t); δp = D_p(δz); o_t+1 = ω(δp)·o_t; re-encode. Only the clouds
        that moved are re-encoded. Interleaving geometry and latent space stops latent errors from
        compounding (paper Fig. "hybrid rollout"). The `articulated` parts (the planner passes
        the drawers seen shut) take the dynamics' latent when they move instead: a drawer
        pulled open shows its inside, which a translated copy of its shut cloud does not, so the
        re-encoded copy still reads as shut. (A drawer seen open and pushed shut re-encodes
        well: its copy's inside goes into the cabinet.)
latent: z_t+1 = z_t + δz (or the absolute prediction) without re-encoding: the eRDTransformer way.

Both take K candidate action sequences at once (a CEM population) and report, for every step,
the decoded relations and the predicted object positions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Final, Protocol

import torch
from torch import Tensor

from p2p_tamp.model.decoders import Relations
from p2p_tamp.model.rd_model import RDModel, action_input, default_slots
from p2p_tamp.registry import Registry
from p2p_tamp.translate import ActionSequence
from p2p_tamp.vocabulary import PRIMITIVES

#: An object's points are moved only when its predicted displacement exceeds this (m), as in the
#: authors' planner: tiny predicted motions of untouched objects are noise, not motion.
MOVE_THRESHOLD: Final = 0.002
_PLACE = PRIMITIVES.index("pick_and_place")


@dataclass(frozen=True)
class RolloutResult:
    """States t = 1..H+1: relations[t] decoded from z_t; displacements (K, H+1, M, 3) of each object
    since t = 1 (metres; xy from δp, z from the hybrid geometry, 0 in latent rollouts); z_H+1."""

    relations: tuple[Relations, ...]
    displacements: Tensor
    z_final: Tensor
    points_final: Tensor | None  # hybrid only: the moved clouds o_H+1


class StepCheck(Protocol):
    """Called after every step t (0-based) with the rows still rolled out (K',) (indices into
    the K candidates), the relations decoded before the step, the displacements (K', M, 3)
    since t = 1 after it, and the latents z (K', M, D) after it (None from a strategy that
    has none to give; the learned constraint checker needs them); returns (K',) bool: the rows
    to roll on (the others stop)."""

    def __call__(
        self,
        t: int,
        rows: Tensor,
        relations: Relations,
        displacement: Tensor,
        z: Tensor | None = None,
        /,
    ) -> Tensor: ...


#: (model, points, mask, actions, slots, features, articulated, shared, check): articulated (M,)
#: bool; shared, when the K candidates start from one observation, points[0] (the hybrid
#: rollout then re-encodes moved clouds with the observed clouds' geometry,
#: `PointConvEncoder.geometry`); check: the `StepCheck`, or None.
RolloutFn = Callable[
    [RDModel, Tensor, Tensor, ActionSequence, Tensor, Tensor, Tensor, bool, StepCheck | None],
    RolloutResult,
]
STRATEGIES: Registry[RolloutFn] = Registry("rollout strategy")


def register(name: str) -> Callable[[RolloutFn], RolloutFn]:
    def wrap(fn: RolloutFn) -> RolloutFn:
        return STRATEGIES.add(name, fn)

    return wrap


def rollout_strategies() -> tuple[str, ...]:
    return STRATEGIES.names()


def rollout(
    strategy: str,
    model: RDModel,
    points: Tensor,
    mask: Tensor,
    actions: ActionSequence,
    slots: Tensor | None = None,
    features: Tensor | None = None,
    articulated: Tensor | None = None,
    check: StepCheck | None = None,
) -> RolloutResult:
    """Roll `model` over `actions` from clouds points (K, M, 128, 3) with mask (K, M).

    features: PointConv features of the first observation, (1, M, F) or (K, M, F); pass them when
    the K candidates share one observation, so it is encoded once and broadcast (an expanded
    `points` costs no memory either). articulated: (M,) bool, parts whose latent comes from
    the dynamics when they move (hybrid; default none). check: called after every step, it
    may stop candidates (a row stopped after step t holds zeros from state t + 2 on: relations,
    displacements, z_final, points_final).
    Runs without autograd.
    """
    fn = STRATEGIES.get(strategy)
    k, m = mask.shape
    slots = default_slots(mask) if slots is None else slots
    shared = features is not None and features.shape[0] == 1
    if articulated is None:
        articulated = torch.zeros(m, dtype=torch.bool, device=mask.device)
    with torch.no_grad():
        if features is None:
            features = model.encode_features(points, mask)
        features = features.expand(k, m, features.shape[-1])
        return fn(model, points, mask, actions, slots, features, articulated, shared, check)


def _centres(points: Tensor) -> Tensor:
    """Bounding-box centres of clouds: (..., P, 3) -> (..., 3)."""
    return (points.amax(-2) + points.amin(-2)) / 2


def _step_inputs(
    actions: ActionSequence, t: int, rows: Tensor
) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    return (
        actions.primitive[rows, t],
        actions.moved[rows, t],
        actions.surface[rows, t],
        actions.params[rows, t],
    )


def _relation_rows(relations: Relations, index: Tensor) -> Relations:
    return Relations(relations.unary[index], relations.spatial[index], relations.feasibility[index])


def _scatter(k: int, rows: Tensor, values: Tensor) -> Tensor:
    """values (K', ...) of `rows` into a (K, ...) tensor of zeros (values itself when K' = K)."""
    if len(rows) == k:
        return values
    full = values.new_zeros(k, *values.shape[1:])
    full[rows] = values
    return full


class _Trace:
    """The states of the rows still rolled out, step by step, and the `StepCheck` that may stop
    some; `result` puts every state back into K rows."""

    def __init__(self, k: int, relations: Relations, displacement: Tensor) -> None:
        self.k = k
        self.rows = torch.arange(k, device=displacement.device)
        self.current = relations
        self.states = [(self.rows, relations, displacement)]

    def step(
        self,
        check: StepCheck | None,
        t: int,
        relations: Relations,
        displacement: Tensor,
        z: Tensor | None = None,
    ) -> Tensor | None:
        """Record the state after step t (its latents z, where the strategy has them) and run
        `check`: the (K',) rows to keep when it stops some, else None."""
        before, self.current = self.current, relations
        self.states.append((self.rows, relations, displacement))
        if check is None:
            return None
        keep = check(t, self.rows, before, displacement, z)
        if bool(keep.all()):
            return None
        self.rows, self.current = self.rows[keep], _relation_rows(relations, keep)
        return keep

    def result(self, z: Tensor, points: Tensor | None) -> RolloutResult:
        k = self.k
        relations = tuple(
            Relations(*(_scatter(k, rows, v) for v in (r.unary, r.spatial, r.feasibility)))
            for rows, r, _ in self.states
        )
        displacements = torch.stack([_scatter(k, rows, d) for rows, _, d in self.states], 1)
        final = None if points is None else _scatter(k, self.rows, points)
        return RolloutResult(relations, displacements, _scatter(k, self.rows, z), final)


@register("hybrid")
def hybrid_rollout(
    model: RDModel,
    points: Tensor,
    mask: Tensor,
    actions: ActionSequence,
    slots: Tensor,
    features: Tensor,
    articulated: Tensor,
    shared: bool,
    check: StepCheck | None,
) -> RolloutResult:
    # Every cloud stays a translated copy of its observed one: their centres, neighbours and
    # densities are found once, not at every re-encode (≈ 19 % of an encode).
    geometry = model.encoder.geometry(points[0]) if shared else None
    z = model.attach_slots(features, mask, slots)
    start = _centres(points)
    trace = _Trace(mask.shape[0], model.decode(z), torch.zeros_like(start))
    for t in range(actions.horizon):
        primitive, moved, surface, params = _step_inputs(actions, t, trace.rows)
        rows = torch.arange(len(primitive), device=mask.device)
        params = action_input(model, points, primitive, moved, params)
        out = model.step(z, mask, primitive, moved, surface, params, slots)
        dp = out.dp  # (K', M, 2)
        moving = (dp.norm(dim=-1) > MOVE_THRESHOLD) & mask
        shift = torch.zeros_like(points[..., 0, :])  # (K', M, 3)
        shift[..., :2] = dp * moving.unsqueeze(-1)
        # z comes from the target surface: the placed object rests on top of its cloud.
        place = (primitive == _PLACE) & (surface >= 0)
        if bool(place.any()):
            r, obj, srf = rows[place], moved[place], surface[place]
            top = points[r, srf, :, 2].amax(-1)
            bottom = points[r, obj, :, 2].amin(-1)
            shift[r, obj, 2] = top - bottom
            moving[r, obj] = True
        points = points + shift.unsqueeze(-2)
        encode = moving & ~articulated
        if bool(encode.any()):
            features = features.clone()  # the first step turns the broadcast view into K rows
            moved_geometry = None if geometry is None else geometry.select(encode.nonzero()[:, 1])
            features[encode] = model.encode_clouds(points[encode], moved_geometry)
        encoded = model.attach_slots(features, mask, slots)
        if bool(articulated.any()):
            # a drawer's latent changes only when it moves, as a re-encode would
            latent = torch.where(moving[..., None], out.z_next, z)
            encoded = torch.where((articulated & mask)[..., None], latent, encoded)
        z = encoded
        keep = trace.step(check, t, model.decode(z), _centres(points) - start, z)
        if keep is not None:
            points, mask, slots, features, z, start = (
                v[keep] for v in (points, mask, slots, features, z, start)
            )
    return trace.result(z, points)


@register("latent")
def latent_rollout(
    model: RDModel,
    points: Tensor,
    mask: Tensor,
    actions: ActionSequence,
    slots: Tensor,
    features: Tensor,
    articulated: Tensor,
    shared: bool,
    check: StepCheck | None,
) -> RolloutResult:
    z = model.attach_slots(features, mask, slots)
    displacement = points.new_zeros(*mask.shape, 3)
    trace = _Trace(mask.shape[0], model.decode(z), displacement)
    for t in range(actions.horizon):
        primitive, moved, surface, params = _step_inputs(actions, t, trace.rows)
        # the latent rollout never moves the clouds: offsets come from o_1 shifted by the
        # displacements predicted so far
        shifted = points.clone()
        shifted[..., :2] += displacement[..., :2].unsqueeze(-2)
        params = action_input(model, shifted, primitive, moved, params)
        out = model.step(z, mask, primitive, moved, surface, params, slots)
        z = out.z_next * mask.unsqueeze(-1).to(out.z_next.dtype)
        displacement = displacement.clone()
        displacement[..., :2] += out.dp
        keep = trace.step(check, t, model.decode(z), displacement, z)
        if keep is not None:
            points, mask, slots, z, displacement = (
                v[keep] for v in (points, mask, slots, z, displacement)
            )
    return trace.result(z, None)


@register("commanded")
def commanded_rollout(
    model: RDModel,
    points: Tensor,
    mask: Tensor,
    actions: ActionSequence,
    slots: Tensor,
    features: Tensor,
    articulated: Tensor,
    shared: bool,
    check: StepCheck | None,
) -> RolloutResult:
    """No dynamics: the manipulated object goes where it is commanded (its cloud centre to the
    place/toss xy) and nothing else moves; relations stay those of the first observation. What a
    myopic planner without a dynamics model assumes (the greedy baseline)."""
    z = model.attach_slots(features, mask, slots)
    relations = model.decode(z)
    start = _centres(points)
    displacement = torch.zeros_like(start)
    trace = _Trace(mask.shape[0], relations, displacement)
    for t in range(actions.horizon):
        primitive, moved, _, params = _step_inputs(actions, t, trace.rows)
        rows = torch.arange(len(primitive), device=mask.device)
        translate = (primitive == _PLACE) | (primitive == PRIMITIVES.index("pick_and_toss"))
        displacement = displacement.clone()
        target = params[:, :2] - start[rows, moved, :2]
        displacement[rows, moved, :2] = torch.where(
            translate.unsqueeze(-1), target, displacement[rows, moved, :2]
        )
        keep = trace.step(check, t, trace.current, displacement, z)
        if keep is not None:
            start, displacement, z = start[keep], displacement[keep], z[keep]
    return trace.result(z, None)
