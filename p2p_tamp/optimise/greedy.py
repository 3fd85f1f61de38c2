"""The greedy baseline (paper: "selects actions to avoid collisions without dynamics prediction
and long-horizon planning"): step by step, the first of K uniform samples whose placement is
collision-free and on its surface, given the observed clouds and the placements chosen so far.
The object is assumed to go exactly where it is commanded (the `commanded` rollout); no goal
score, no look-ahead.

Collisions are checked with python-fcl on the observed clouds: each movable object is the
convex hull of its cloud, the placed one moved by its commanded displacement and set on its
target's top; a placement collides when it comes within the problem's clearance of another
object's hull.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Final

import fcl
import numpy as np
import torch

from p2p_tamp.convex import convex_geometry, convex_hull
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.optimise.cem import OptimiseResult, OptimiseStatus
from p2p_tamp.optimise.evaluate import CONSTRAINTS, evaluate
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.vocabulary import MAX_PARAMETERS

_DISTANCE: Final = fcl.DistanceRequest(enable_signed_distance=True)


def greedy(
    model: RDModel, problem: OptimisationProblem, samples: int, generator: torch.Generator
) -> OptimiseResult:
    start = time.perf_counter()
    h = problem.horizon
    chosen = torch.zeros(h, MAX_PARAMETERS)
    rejections = {c: [0] * h for c in CONSTRAINTS}
    hulls = _cloud_hulls(problem)
    offsets = {i: np.zeros(3) for i in hulls}  # where each hull is moved to by the plan so far
    found = True
    names = problem.detection.names
    for t, step in enumerate(problem.steps):
        low, high = torch.as_tensor(step.low), torch.as_tensor(step.high)
        params = chosen[: t + 1].expand(samples, t + 1, MAX_PARAMETERS).clone()
        draw = low + (high - low) * torch.rand(samples, MAX_PARAMETERS, generator=generator)
        draw[:, step.dims :] = 0.0
        params[:, t] = draw
        partial = replace(problem, steps=problem.steps[: t + 1])
        result = evaluate(model, "commanded", partial, params)
        m = names.index(step.obj)
        moves = result.rollout.displacements[:, t + 1, m].numpy().astype(np.float64)  # (K, 3)
        if step.region is not None and m in hulls:
            moves[:, 2] = step.region.top - problem.detection.scene.points[0, m, :, 2].min().item()
        row = None
        for k in range(samples):
            off_surface = bool(result.violations["off-surface"][k, t])
            rejections["off-surface"][t] += off_surface
            if off_surface:
                continue
            if step.region is not None and _collides(
                hulls, offsets, m, moves[k], problem.clearance
            ):
                rejections["collision"][t] += 1
                continue
            row = k
            break
        found &= row is not None
        row = 0 if row is None else row
        chosen[t] = params[row, t]
        if m in offsets:
            offsets[m] = moves[row]
    status = OptimiseStatus.SOLVED if found else OptimiseStatus.INFEASIBLE
    return OptimiseResult(
        status,
        chosen.numpy().astype(np.float32),
        1.0 if found else 0.0,
        found,
        (),
        {c: tuple(v) for c, v in rejections.items()},
        samples * h,
        (),
        (),
        time.perf_counter() - start,
    )


def _cloud_hulls(problem: OptimisationProblem) -> dict[int, tuple[fcl.Convex, np.ndarray]]:
    """Per present movable object: the fcl convex hull of its observed cloud (vertices relative
    to the cloud's mean) and that mean (3,), world frame."""
    points = problem.detection.scene.points[0].numpy().astype(np.float64)
    present = problem.detection.scene.mask[0].numpy() & problem.movable
    hulls = {}
    for i in np.flatnonzero(present):
        centre = points[i].mean(0)
        hulls[int(i)] = (convex_geometry(*convex_hull(points[i] - centre, joggle=True)), centre)
    return hulls


def _collides(
    hulls: dict[int, tuple[fcl.Convex, np.ndarray]],
    offsets: dict[int, np.ndarray],
    moved: int,
    move: np.ndarray,
    clearance: float,
) -> bool:
    """Whether object `moved`, displaced by `move` (3,) from where it was observed, comes within
    `clearance` (m) of another object's hull where the plan so far has put it."""
    shape, centre = hulls[moved]
    placed = fcl.CollisionObject(shape, fcl.Transform(centre + move))
    for other, (geometry, where) in hulls.items():
        if other == moved:
            continue
        obstacle = fcl.CollisionObject(geometry, fcl.Transform(where + offsets[other]))
        if fcl.distance(placed, obstacle, _DISTANCE, fcl.DistanceResult()) < clearance:
            return True
    return False
