"""A packing seed for CEM: where a greedy packing of the *observed* footprints would put the
objects a skeleton places together on one surface.

Uniform samples almost never draw a tight arrangement (two small objects side by side in one row
of a narrow shelf, then the large ones behind): the joint feasible set is a sliver of the
search space. The seed packs the objects' footprints (`OptimisationProblem.extents`, moved as the rollout
moves them) largest first, back-most then left-most on a grid of the target's free region, with
the objects that stay on the surface as obstacles. It uses only the observation; CEM then draws
part of its first population around it, and the model still checks and scores every candidate.
"""

from __future__ import annotations

from typing import Final

import numpy as np
import torch

from p2p_tamp.optimise.evaluate import separation
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.vocabulary import MAX_PARAMETERS

#: Grid step (m) of the candidate positions, and the room (m) kept beyond the constraints'.
GRID: Final = 0.002
MARGIN: Final = 0.001


def packing_seed(problem: OptimisationProblem) -> tuple[np.ndarray, np.ndarray] | None:
    """(H, MAX_PARAMETERS) world-frame parameters and (H,) bool: which steps have a seed (the
    placements onto a surface that receives two or more objects and where the packing found
    room). None when no step has one."""
    detection = problem.detection
    names = detection.names
    points = detection.scene.points[0]
    present = detection.scene.mask[0].numpy()
    extents = problem.extents
    centre, axes, half = extents.centre, extents.axes, extents.half
    box_lo, box_hi = extents.low[:, :2], extents.high[:, :2]
    anchor = extents.anchor  # what a place step's (x, y) sets
    by_target: dict[str, dict[int, int]] = {}
    for t, step in enumerate(problem.steps):
        if step.primitive == "pick_and_place" and step.region is not None and step.dims == 2:
            by_target.setdefault(str(step.target), {})[names.index(step.obj)] = t
    moved = {names.index(s.obj) for s in problem.steps}
    seed = np.zeros((problem.horizon, MAX_PARAMETERS), np.float32)
    has = np.zeros(problem.horizon, bool)
    for placing in by_target.values():
        if len(placing) < 2:
            continue  # one placement: uniform samples find room for it
        region = problem.steps[next(iter(placing.values()))].region
        assert region is not None
        r_lo = torch.as_tensor(region.low, dtype=points.dtype)
        r_hi = torch.as_tensor(region.high, dtype=points.dtype)
        placed = [
            i
            for i in range(len(names))
            if present[i]
            and problem.movable[i]
            and i not in moved
            and bool(((centre[i] >= r_lo) & (centre[i] <= r_hi)).all())
        ]
        grid = _grid(region.low, region.high)  # (G, 2) cloud centres, back-most first
        for i in sorted(placing, key=lambda j: -float(half[j].prod())):
            t = placing[i]
            step = problem.steps[t]
            shift = grid - anchor[i]  # (G, 2)
            ok = ((box_lo[i] + shift) >= r_lo + MARGIN).all(-1)
            ok &= ((box_hi[i] + shift) <= r_hi - MARGIN).all(-1)
            ok &= (grid >= torch.as_tensor(step.low[:2])).all(-1)
            ok &= (grid <= torch.as_tensor(step.high[:2])).all(-1)
            if placed:
                others = centre[placed].expand(len(grid), len(placed), 2)
                gap = separation(
                    centre[i] + shift, axes[i], half[i], others, axes[placed], half[placed]
                )
                ok &= gap.amin(-1) >= problem.clearance + MARGIN
            hits = torch.nonzero(ok).flatten()
            if not len(hits):
                continue  # no room left for this one in the packing: CEM searches it alone
            row = int(hits[0])
            seed[t, :2] = grid[row].numpy()
            has[t] = True
            # From now on this object stands where the seed puts it.
            centre = centre.clone()
            centre[i] = centre[i] + shift[row]
            placed.append(i)
    return (seed, has) if has.any() else None


def _grid(low: np.ndarray, high: np.ndarray) -> torch.Tensor:
    """Points of a GRID-spaced grid over [low, high] (2,), ordered back (high y) first, then
    left (low x) first."""
    xs = np.arange(low[0], high[0] + 1e-9, GRID)
    ys = np.arange(high[1], low[1] - 1e-9, -GRID)
    yy, xx = np.meshgrid(ys, xs, indexing="ij")
    return torch.as_tensor(np.stack([xx.ravel(), yy.ravel()], -1), dtype=torch.float32)
