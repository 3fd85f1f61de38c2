"""Constraint check and goal score of a whole CEM population in one batched rollout (Eq. 3).

Constraints, per candidate and step t (the step's action a_t):
* ``blocked``: a feasibility predicate on the object a_t manipulates exceeds its calibrated
  threshold in z_t, i.e. some other object blocks it (blocking_behind ∨ blocking_inside);
* ``collision``: after a_t the placed object's predicted cloud box overlaps another movable
  object's box (xy by more than the tolerance, and in z), objects inside it excepted;
* ``off-surface``: after a_t the placed object's footprint leaves its target's free region.
Boxes are the axis-aligned boxes of the clouds, moved by the rollout's predicted xy displacement;
a placed object's z is set on the target's top (as the hybrid rollout and the robot do), for
every rollout strategy alike. The score is ∏ of the goal facts' probabilities at z_H+1.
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

CONSTRAINTS: Final = ("blocked", "collision", "off-surface")
#: Gap required between two predicted cloud boxes in xy (m): partial-view clouds are smaller
#: than the objects by a few millimetres, and execution tolerates 5 mm of interpenetration.
CLEARANCE: Final = 0.004
#: How far a placed footprint may stick out of its region (m).
SURFACE_TOLERANCE: Final = 0.01
_TRANSLATIONS: Final = ("pick_and_place", "pick_and_toss")


@dataclass(frozen=True, eq=False)
class Evaluation:
    """score (K,); violations: constraint → (K, H) bool; feasible (K,) bool; the rollout."""

    score: Tensor
    violations: dict[str, Tensor]
    feasible: Tensor
    rollout: RolloutResult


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
    model: RDModel, strategy: str, problem: OptimisationProblem, params: Tensor
) -> Evaluation:
    """Roll out K candidates `params` (K, H, MAX_PARAMETERS), world frame, and check them."""
    detection = problem.detection
    names = detection.names
    k, h = params.shape[0], problem.horizon
    scene = detection.scene.expand(k)
    steps = [(s.primitive, s.obj, s.target) for s in problem.steps]
    actions = action_rows(names, steps, params)
    result = rollout(
        strategy, model, scene.points, scene.mask, actions, scene.slots, detection.features
    )
    present = detection.scene.mask[0]
    movable = torch.as_tensor(problem.movable) & present
    thresholds = problem.thresholds
    points = detection.scene.points[0]
    low0 = torch.where(present[:, None], points.amin(1), torch.inf)  # (M, 3)
    high0 = torch.where(present[:, None], points.amax(1), -torch.inf)
    z_shift = torch.zeros(k, len(names))
    violations = {c: torch.zeros(k, h, dtype=torch.bool) for c in CONSTRAINTS}
    for t, step in enumerate(problem.steps):
        rel = result.relations[t]
        m = names.index(step.obj)
        others = movable.clone()
        others[m] = False
        blocking = (rel.feasibility[:, :, m, 0] > thresholds.blocking_behind) | (
            rel.feasibility[:, :, m, 1] > thresholds.blocking_inside
        )
        violations["blocked"][:, t] = (blocking & others).any(-1)
        if step.primitive not in _TRANSLATIONS or step.region is None:
            continue
        region = step.region
        z_shift[:, m] = region.top - low0[m, 2]
        xy = result.displacements[:, t + 1, :, :2]  # (K, M, 2) since t = 1
        low = torch.cat([low0[:, :2] + xy, (low0[:, 2] + z_shift)[..., None]], -1)
        high = torch.cat([high0[:, :2] + xy, (high0[:, 2] + z_shift)[..., None]], -1)
        placed_lo, placed_hi = low[:, m], high[:, m]  # (K, 3)
        overlap_xy = (
            torch.minimum(placed_hi[:, None, :2], high[..., :2])
            - torch.maximum(placed_lo[:, None, :2], low[..., :2])
        ).amin(-1)  # (K, M) > 0 when the footprints overlap
        overlap_z = torch.minimum(placed_hi[:, None, 2], high[..., 2]) > torch.maximum(
            placed_lo[:, None, 2], low[..., 2]
        )
        carried = rel.spatial[:, :, m, 8] > thresholds.inside  # inside(o, m): travels with m
        hits = (overlap_xy > -CLEARANCE) & overlap_z & others & ~carried
        violations["collision"][:, t] = hits.any(-1)
        r_lo = torch.as_tensor(region.low, dtype=low.dtype) - SURFACE_TOLERANCE
        r_hi = torch.as_tensor(region.high, dtype=low.dtype) + SURFACE_TOLERANCE
        outside = (placed_lo[:, :2] < r_lo).any(-1) | (placed_hi[:, :2] > r_hi).any(-1)
        violations["off-surface"][:, t] = outside
    scored, _ = scored_goal(problem)
    final = result.relations[-1]
    score = torch.ones(k)
    for fact, indices in scored:
        score = score * fact_score(final, fact, indices)
    feasible = ~torch.stack([v.any(-1) for v in violations.values()]).any(0)
    return Evaluation(score, violations, feasible, result)
