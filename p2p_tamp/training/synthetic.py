"""Synthetic transitions with learnable structure, for tests and smoke runs (no simulator).

Objects are random boxes' surface points on a table; labels are simple geometric functions of the
object centres (left/right/front/behind/above/below from centre order, contact from distance), and
each action moves the chosen object by its (x, y) parameters. Not a substitute for sim data.
"""

from __future__ import annotations

import numpy as np

from p2p_tamp.vocabulary import (
    FEASIBILITY_PREDICATES,
    MAX_PARAMETERS,
    POINTS_PER_OBJECT,
    PRIMITIVES,
    SPATIAL_PREDICATES,
    UNARY_PREDICATES,
)


def _labels(centres: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    b, m, _ = centres.shape
    diff = centres[:, :, None, :] - centres[:, None, :, :]  # (B, M, M, 3): a − b
    spatial = np.zeros((b, m, m, len(SPATIAL_PREDICATES)), np.float32)
    # Vocabulary order: left, right, front, behind, above, below, contact, boundary, inside.
    spatial[..., 0] = diff[..., 0] < -0.05
    spatial[..., 1] = diff[..., 0] > 0.05
    spatial[..., 2] = diff[..., 1] < -0.05
    spatial[..., 3] = diff[..., 1] > 0.05
    spatial[..., 4] = diff[..., 2] > 0.05
    spatial[..., 5] = diff[..., 2] < -0.05
    spatial[..., 6] = np.linalg.norm(diff, axis=-1) < 0.12
    pair = mask[:, :, None] & mask[:, None, :]
    spatial *= pair[..., None]
    unary = np.zeros((b, m, len(UNARY_PREDICATES)), np.float32)
    unary[..., 0] = mask
    feasibility = np.zeros((b, m, m, len(FEASIBILITY_PREDICATES)), np.float32)
    return unary, spatial, feasibility


def synthetic_arrays(
    count: int, num_objects: int, rng: np.random.Generator, min_objects: int = 2
) -> dict[str, np.ndarray]:
    """Arrays in the `TransitionBatch.from_numpy` format: `count` transitions, M = num_objects."""
    b, m, p = count, num_objects, POINTS_PER_OBJECT
    present = rng.integers(min_objects, m + 1, size=b)
    mask = np.arange(m)[None, :] < present[:, None]
    centres = np.concatenate(
        [rng.uniform(0.3, 0.9, (b, m, 2)), rng.uniform(0.75, 0.95, (b, m, 1))], -1
    ).astype(np.float32)
    half = rng.uniform(0.02, 0.05, (b, m, 1, 3)).astype(np.float32)
    unit = rng.uniform(-1.0, 1.0, (b, m, p, 3)).astype(np.float32)
    face = rng.integers(0, 3, (b, m, p))
    np.put_along_axis(unit, face[..., None], np.sign(unit.take(0, -1))[..., None], -1)
    offsets = unit * half
    moved = (rng.random(b) * present).astype(np.int64)
    params = np.zeros((b, MAX_PARAMETERS), np.float32)
    params[:, :2] = rng.uniform(-0.15, 0.15, (b, 2))
    delta = np.zeros_like(centres)
    delta[np.arange(b), moved, :2] = params[:, :2]
    centres_t1 = centres + delta
    unary_t, spatial_t, feasibility_t = _labels(centres, mask)
    unary_t1, spatial_t1, feasibility_t1 = _labels(centres_t1, mask)
    zero = ~mask[..., None, None]
    points_t = np.where(zero, 0.0, centres[:, :, None] + offsets).astype(np.float32)
    points_t1 = np.where(zero, 0.0, centres_t1[:, :, None] + offsets).astype(np.float32)
    return {
        "points_t": points_t,
        "points_t1": points_t1,
        "positions_t": centres * mask[..., None],
        "positions_t1": centres_t1 * mask[..., None],
        "mask": mask,
        "unary_t": unary_t,
        "unary_t1": unary_t1,
        "spatial_t": spatial_t,
        "spatial_t1": spatial_t1,
        "feasibility_t": feasibility_t,
        "feasibility_t1": feasibility_t1,
        "primitive": np.full(b, PRIMITIVES.index("pick_and_place"), np.int64),
        "moved": moved,
        "surface": np.full(b, -1, np.int64),
        "params": params,
    }
