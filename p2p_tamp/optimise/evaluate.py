"""Constraint check and goal score of a whole CEM population in one batched rollout (Eq. 3).

Constraints, per candidate and step t (the step's action a_t):
* ``blocked``: a feasibility predicate on the object a_t manipulates exceeds its calibrated
  threshold in z_t, i.e. some other object blocks it (blocking_behind ∨ blocking_inside);
* ``collision``: after a_t the placed object's predicted footprint comes within the clearance of
  another movable object's footprint (and their z ranges overlap), objects inside it excepted;
* ``off-surface``: after a_t the placed object's cloud box leaves its target's free region.
A footprint is the cloud's minimum-area xy rectangle (orientation searched in 5° steps: a box
standing diagonally takes the room it takes, not that of its axis-aligned box), moved by the rollout's predicted xy displacement; orientations do not change (pick-
and-place keeps them). A placed object's z is set on the target's top (as the hybrid rollout and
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
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.rollout.strategies import RolloutResult, rollout
from p2p_tamp.symbolic.facts import fact_value, relation_lookup
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.translate import action_rows
from p2p_tamp.vocabulary import SPATIAL_PREDICATES

CONSTRAINTS: Final = ("blocked", "collision", "contact", "off-surface")
#: Angle step (degrees) of the footprint rectangles' orientation search.
FOOTPRINT_STEP: Final = 5.0
#: How far a placed footprint may stick out of its region (m).
SURFACE_TOLERANCE: Final = 0.01
_TRANSLATIONS: Final = ("pick_and_place", "pick_and_toss")
_CONTACT: Final = SPATIAL_PREDICATES.index("contact")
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
    steps = [(s.primitive, s.obj, s.target) for s in problem.steps]
    actions = action_rows(names, steps, params)
    present = detection.scene.mask[0]
    movable = torch.as_tensor(problem.movable) & present
    thresholds = problem.thresholds
    points = detection.scene.points[0]
    low0 = torch.where(present[:, None], points.amin(1), torch.inf)  # (M, 3)
    high0 = torch.where(present[:, None], points.amax(1), -torch.inf)
    centre0, axes0, half0 = footprints(points[..., :2])
    z_shift = torch.zeros(len(names))  # placed objects rest on their target's top
    violations = {c: torch.zeros(k, h, dtype=torch.bool) for c in CONSTRAINTS}
    shortfall = torch.zeros(k)
    stopped = torch.zeros(k, dtype=torch.bool)
    margin = torch.full((k,), torch.inf)

    geometric = problem.checker in ("geometric", "both")
    learned = problem.checker in ("learned", "both")
    measured = geometric or room

    def contact_after(s: int, rows: Tensor, rel: Relations) -> None:
        """The learned checker for step s, from `rel` decoded after it: contact between the
        placed object and another movable one (not its target, nothing inside it)."""
        step = problem.steps[s]
        if step.primitive not in _TRANSLATIONS or step.region is None:
            return
        m = names.index(step.obj)
        others = movable.clone()
        others[m] = False
        if step.target in names:
            others[names.index(step.target)] = False
        carried = rel.spatial[:, :, m, _INSIDE] > thresholds.inside  # inside(o, m)
        contact = rel.spatial[:, m, :, _CONTACT]  # contact(m, o) (K', M)
        near = others & ~carried
        violations["contact"][rows, s] = ((contact > thresholds.contact) & near).any(-1)
        shortfall[rows] += ((contact - thresholds.contact).clamp(min=0) * near).sum(-1)

    def check(t: int, rows: Tensor, rel: Relations, moved: Tensor) -> Tensor:
        """Step t's constraints for candidates `rows`, from the relations before it and the
        displacements (K', M, 3) after it; the rows to roll on. The relations before step t
        are those after step t − 1: the learned checker judges the step before."""
        step = problem.steps[t]
        m = names.index(step.obj)
        if learned and t > 0:
            contact_after(t - 1, rows, rel)
        others = movable.clone()
        others[m] = False
        blocking = (rel.feasibility[:, :, m, 0] > thresholds.blocking_behind) | (
            rel.feasibility[:, :, m, 1] > thresholds.blocking_inside
        )
        violations["blocked"][rows, t] = (blocking & others).any(-1)
        if step.primitive in _TRANSLATIONS and step.region is not None:
            region = step.region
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
    result = rollout(
        strategy,
        model,
        scene.points,
        scene.mask,
        actions,
        scene.slots,
        detection.features,
        articulated,
        check,
    )
    final = result.relations[-1]
    if learned:  # the last step, from the final relations (rows stopped early stay rejected)
        contact_after(h - 1, torch.arange(k), final)
    scored, _ = scored_goal(problem)
    score = torch.ones(k)
    for fact, indices in scored:
        score = score * fact_score(final, fact, indices)
    score = torch.where(stopped, 0.0, score)
    feasible = ~torch.stack([v.any(-1) for v in violations.values()]).any(0)
    return Evaluation(score, violations, feasible, result, shortfall, stopped, margin)


def footprints(xy: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Minimum-area rectangles around clouds `xy` (M, P, 2): centres (M, 2), axes (M, 2, 2)
    (columns, unit) and half-extents (M, 2). The rectangle's orientation is searched every
    FOOTPRINT_STEP degrees over a quarter turn (a partial cloud's principal axes are not its
    object's: two visible faces of a box form an L)."""
    mean = xy.mean(1, keepdim=True)
    centred = xy - mean  # (M, P, 2)
    angles = torch.deg2rad(torch.arange(0.0, 90.0, FOOTPRINT_STEP, dtype=xy.dtype))  # (A,)
    cos, sin = torch.cos(angles), torch.sin(angles)
    axes = torch.stack([torch.stack([cos, sin], -1), torch.stack([-sin, cos], -1)], -1)  # (A, 2, 2)
    along = torch.einsum("mpi,aij->mapj", centred, axes)  # (M, A, P, 2)
    lo, hi = along.amin(2), along.amax(2)  # (M, A, 2)
    best = (hi - lo).prod(-1).argmin(-1)  # (M,)
    rows = torch.arange(len(xy))
    lo, hi, chosen = lo[rows, best], hi[rows, best], axes[best]  # (M, 2), (M, 2), (M, 2, 2)
    centre = mean[:, 0] + (chosen @ ((lo + hi) / 2)[..., None])[..., 0]
    return centre, chosen, (hi - lo) / 2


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
