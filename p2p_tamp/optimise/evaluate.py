"""Constraint check and goal score of a whole CEM population in one batched rollout (Eq. 3).

Constraints, per candidate and step t (the step's action a_t):
* ``blocked``: a feasibility predicate on the object a_t manipulates exceeds its calibrated
  threshold in z_t, i.e. some other object blocks it (blocking_behind ∨ blocking_inside);
* ``collision``: after a_t the placed object's predicted footprint comes within the clearance of
  another movable object's footprint (and their z ranges overlap), objects inside it excepted;
* ``interpenetration`` (the learned checker, `OptimisationProblem.checker`): after a_t the
  checkpoint's interpenetration decoder (`model.interpenetration`), reading the rollout's
  latents and the moved clouds' boxes, puts the placed object into another movable object
  with a probability above its calibrated threshold, objects inside it excepted;
* ``off-surface``: after a_t the placed object's box leaves its target's free region.
A footprint is the object's xy rectangle (`OptimisationProblem.extents`: the cloud's
minimum-area rectangle, orientation searched in 5° steps, or `learned_extents`), moved by
the rollout's predicted xy displacement; orientations do not change (pick-and-place keeps
them). A placed object's z is set on the target's top (as the hybrid rollout and
the robot do), for every rollout strategy alike. The score is ∏ of the goal facts' probabilities at z_H+1.

The constraints are checked as the rollout goes. Given the CEM's number of elites E, a candidate
stops being rolled out after the step at which it first violates one, once E others have cleared
every step so far: the CEM ranks feasible candidates first, then infeasible ones by the steps
they clear, so it can no longer be among the E elites or the best, and its remaining steps are
model work for nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import torch
from torch import Tensor

from p2p_tamp.model.decoders import Relations
from p2p_tamp.model.extent import cloud_geometry
from p2p_tamp.model.interpenetration import placed_boxes
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.rollout.strategies import RolloutResult, rollout
from p2p_tamp.symbolic.facts import fact_value, relation_lookup
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.translate import action_rows
from p2p_tamp.vocabulary import SPATIAL_PREDICATES

CONSTRAINTS: Final = ("blocked", "collision", "interpenetration", "off-surface")
#: How far a placed footprint may stick out of its region (m).
SURFACE_TOLERANCE: Final = 0.01
_TRANSLATIONS: Final = ("pick_and_place", "pick_and_toss")
_INSIDE: Final = SPATIAL_PREDICATES.index("inside")


@dataclass(frozen=True, eq=False)
class Evaluation:
    """score (K,); violations: constraint → (K, H) bool; feasible (K,) bool; the rollout;
    shortfall (K,): metres by which the placements miss the clearance and the surfaces, summed
    (0 when no geometric constraint is violated), for ranking infeasible candidates; stopped
    (K,) bool: candidates not rolled out to the end (`evaluate`'s elites), whose later steps
    count no violations and whose score is 0; margin (K,): the room (m) the placements leave,
    the smallest over them of the footprint's gap to a near movable object's and its distance
    to its region's edges (inf without a placement, or where not measured: `evaluate`'s room),
    for preferring the roomier of two plans."""

    score: Tensor
    violations: dict[str, Tensor]
    feasible: Tensor
    rollout: RolloutResult
    shortfall: Tensor
    stopped: Tensor
    margin: Tensor


def fact_score(relations: Relations, fact: Fact, indices: tuple[int, ...]) -> Tensor:
    """(K,) probability of a PDDL fact from decoded relations, by its definition."""
    score: Tensor = fact_value(fact.predicate, lambda r: relations.get(r, *indices))
    return score


def scored_goal(
    problem: OptimisationProblem,
) -> tuple[list[tuple[Fact, tuple[int, ...]]], list[Fact]]:
    """Goal facts the model can score (on observed, present objects), and those it cannot."""
    names = problem.detection.names
    present = problem.detection.scene.mask[0]
    lookup = relation_lookup(names)
    scored, unscored = [], []
    for fact in problem.goal:
        try:
            indices = lookup(fact)
        except ValueError:
            unscored.append(fact)
            continue
        if all(bool(present[i]) for i in indices):
            scored.append((fact, indices))
        else:
            unscored.append(fact)
    return scored, unscored


def evaluate(
    model: RDModel,
    strategy: str,
    problem: OptimisationProblem,
    params: Tensor,
    elites: int | None = None,
    room: bool = False,
) -> Evaluation:
    """Roll out K candidates `params` (K, H, MAX_PARAMETERS), world frame, and check them.
    elites: stop candidates that can no longer rank among this many best (module docstring);
    None rolls every candidate to the end. room: measure `Evaluation.margin` even when the
    checker is the learned one alone (the geometric checker measures it anyway)."""
    detection = problem.detection
    names = detection.names
    k, h = params.shape[0], problem.horizon
    scene = detection.scene.expand(k)
    extents = problem.extents
    steps = [(s.primitive, s.obj, s.target) for s in problem.steps]
    actions = action_rows(names, steps, model_params(problem, params))
    present = detection.scene.mask[0]
    movable = torch.as_tensor(problem.movable) & present
    thresholds = problem.thresholds
    low0, high0 = extents.low, extents.high  # (M, 3)
    centre0, axes0, half0 = extents.centre, extents.axes, extents.half
    z_shift = torch.zeros(len(names))  # placed objects rest on their target's top
    violations = {c: torch.zeros(k, h, dtype=torch.bool) for c in CONSTRAINTS}
    shortfall = torch.zeros(k)
    stopped = torch.zeros(k, dtype=torch.bool)
    margin = torch.full((k,), torch.inf)

    geometric = problem.checker in ("geometric", "both")
    learned = problem.checker in ("learned", "both")
    measured = geometric or room

    decoder = problem.interpenetration
    if learned and decoder is None:
        raise ValueError(
            "the learned checker needs the checkpoint's interpenetration decoder "
            "(OptimisationProblem.interpenetration)"
        )
    observed = detection.scene.points[0]
    cloud_low, cloud_high = observed.amin(1), observed.amax(1)
    cloud_shape = cloud_geometry(observed)[1] if learned else None  # (M, SHAPE_DIM)

    def interpenetration(t: int, rows: Tensor, rel: Relations, moved: Tensor, z: Tensor) -> None:
        """The learned checker for placement step t: the decoder on the latents z (K', M, D)
        and the clouds' boxes after it (`placed_boxes`: the placed one where the robot puts
        it), against every other movable object (not the target, nothing inside the placed
        one)."""
        assert decoder is not None
        step = problem.steps[t]
        m = names.index(step.obj)
        others = movable.clone()
        others[m] = False
        if step.target in names:
            others[names.index(step.target)] = False
        carried = rel.spatial[:, :, m, _INSIDE] > thresholds.inside  # inside(o, m)
        near = others & ~carried
        assert cloud_shape is not None
        low, high = placed_boxes(cloud_low, cloud_high, moved, m, params[rows, t, :2])
        p = decoder.probability(z, m, cloud_shape, low, high)  # (K', M)
        threshold = decoder.config.threshold
        violations["interpenetration"][rows, t] = ((p > threshold) & near).any(-1)
        shortfall[rows] += ((p - threshold).clamp(min=0) * near).sum(-1)

    def check(
        t: int, rows: Tensor, rel: Relations, moved: Tensor, z: Tensor | None = None
    ) -> Tensor:
        """Step t's constraints for candidates `rows`, from the relations before it, the
        displacements (K', M, 3) and the latents after it; the rows to roll on."""
        step = problem.steps[t]
        m = names.index(step.obj)
        placement = step.primitive in _TRANSLATIONS and step.region is not None
        if learned and placement:
            if z is None:
                raise ValueError(
                    f"rollout strategy {strategy!r} gives its check no latents, which the "
                    "learned checker reads"
                )
            interpenetration(t, rows, rel, moved, z)
        others = movable.clone()
        others[m] = False
        blocking = (rel.feasibility[:, :, m, 0] > thresholds.blocking_behind) | (
            rel.feasibility[:, :, m, 1] > thresholds.blocking_inside
        )
        violations["blocked"][rows, t] = (blocking & others).any(-1)
        if placement:
            region = step.region
            assert region is not None
            z_shift[m] = region.top - low0[m, 2]
            xy = moved[..., :2]  # (K', M, 2) since t = 1
            lift = z_shift.expand(len(rows), -1)  # (K', M)
            low = torch.cat([low0[:, :2] + xy, (low0[:, 2] + lift)[..., None]], -1)
            high = torch.cat([high0[:, :2] + xy, (high0[:, 2] + lift)[..., None]], -1)
            placed_lo, placed_hi = low[:, m], high[:, m]  # (K', 3)
            missed = torch.zeros(len(rows))
            edge_lo = torch.as_tensor(region.low, dtype=low.dtype)
            edge_hi = torch.as_tensor(region.high, dtype=low.dtype)
            if measured:  # the footprints' gap (the learned checker reads the decoder instead)
                centre = centre0 + xy  # (K', M, 2)
                gap = separation(centre[:, m], axes0[m], half0[m], centre, axes0, half0)
                overlap_z = torch.minimum(placed_hi[:, None, 2], high[..., 2]) > torch.maximum(
                    placed_lo[:, None, 2], low[..., 2]
                )
                carried = rel.spatial[:, :, m, _INSIDE] > thresholds.inside  # moves with m
                near = overlap_z & others & ~carried
                if geometric:
                    violations["collision"][rows, t] = ((gap < problem.clearance) & near).any(-1)
                    missed += ((problem.clearance - gap).clamp(min=0) * near).sum(-1)
                edge = torch.minimum(placed_lo[:, :2] - edge_lo, edge_hi - placed_hi[:, :2])
                left = torch.minimum(torch.where(near, gap, torch.inf).amin(-1), edge.amin(-1))
                margin[rows] = torch.minimum(margin[rows], left)
            r_lo, r_hi = edge_lo - SURFACE_TOLERANCE, edge_hi + SURFACE_TOLERANCE
            outside = (placed_lo[:, :2] < r_lo).any(-1) | (placed_hi[:, :2] > r_hi).any(-1)
            violations["off-surface"][rows, t] = outside
            missed += (r_lo - placed_lo[:, :2]).clamp(min=0).sum(-1)
            missed += (placed_hi[:, :2] - r_hi).clamp(min=0).sum(-1)
            shortfall[rows] += missed
        keep = torch.ones(len(rows), dtype=torch.bool)
        if elites is None or t == h - 1:
            return keep
        clean = ~torch.stack([v[:, : t + 1].any(-1) for v in violations.values()]).any(0)  # (K,)
        if int(clean.sum()) < elites:
            return keep
        keep = clean[rows]
        stopped[rows[~keep]] = True
        return keep

    # A shut drawer's translated cloud shows no inside when pulled open (the rollout's note).
    articulated = torch.as_tensor(problem.shut_drawers) & present
    # A placed cloud rests on its target's top (the hybrid rollout), which is its cloud's
    # highest point unless the extents put a fixed part's top lower (a dilated shelf's, from
    # the map): its cloud is cut there. Fixed parts are never re-encoded.
    clouds = detection.scene.points.clone()
    top = torch.where(movable, torch.inf, extents.high[:, 2])
    clouds[..., 2] = torch.minimum(clouds[..., 2], top[None, :, None])
    result = rollout(
        strategy,
        model,
        clouds.expand(k, *clouds.shape[1:]),
        scene.mask,
        actions,
        scene.slots,
        detection.features,
        articulated,
        check,
    )
    final = result.relations[-1]
    scored_relations = final if problem.scaling is None else problem.scaling.apply(final)
    scored, _ = scored_goal(problem)
    score = torch.ones(k)
    for fact, indices in scored:
        score = score * fact_score(scored_relations, fact, indices)
    score = torch.where(stopped, 0.0, score)
    feasible = ~torch.stack([v.any(-1) for v in violations.values()]).any(0)
    return Evaluation(score, violations, feasible, result, shortfall, stopped, margin)


def model_params(problem: OptimisationProblem, params: Tensor) -> Tensor:
    """The robot's parameters (K, H, MAX_PARAMETERS), world frame, as the model reads them. A
    placement's (x, y) is where the robot puts the object's centre, and the model reads it
    against the cloud's box centre (`model.rd_model.target_offset`, trained on exact masks,
    where the two agree). Where the extents place the object's centre elsewhere in its cloud
    (the extent decoder's box of a dilated cloud), the placement is moved by the difference,
    so that the model is told the displacement the robot will make."""
    points = problem.detection.scene.points[0]
    offset = (points.amin(1) + points.amax(1))[:, :2] / 2 - problem.extents.anchor  # (M, 2)
    shifted = params.clone()
    for t, step in enumerate(problem.steps):
        if step.primitive in _TRANSLATIONS:
            shifted[:, t, :2] += offset[problem.detection.names.index(step.obj)]
    return shifted


def separation(
    centre_a: Tensor,
    axes_a: Tensor,
    half_a: Tensor,
    centre_b: Tensor,
    axes_b: Tensor,
    half_b: Tensor,
) -> Tensor:
    """Separating-axis gap (m) between rectangle a (K, 2), (2, 2), (2,) and rectangles b
    (K, M, 2), (M, 2, 2), (M, 2): the largest gap along one of the four edge normals, negative
    when they overlap. Returns (K, M)."""
    normals = torch.cat(
        [axes_a.T.expand(len(axes_b), 2, 2), axes_b.transpose(1, 2)], 1
    )  # (M, 4, 2)
    reach_a = ((normals @ axes_a).abs() * half_a).sum(-1)  # (M, 4)
    reach_b = ((normals @ axes_b).abs() * half_b[:, None, :]).sum(-1)  # (M, 4)
    offset = centre_b - centre_a[:, None]  # (K, M, 2)
    distance = (offset[:, :, None, :] * normals).sum(-1).abs()  # (K, M, 4)
    return (distance - reach_a - reach_b).amax(-1)
