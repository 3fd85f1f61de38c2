"""A mapped surface's partial cloud completed from the map.

A camera raised or turned away from the training view sees only part of a shelf: the shelf above
hides its back. The robot knows its furniture (the map), so the part of the board's top face that
the cloud leaves uncovered is filled with points on that face, and the union is sampled back to
the cloud's size by farthest-point sampling. Without this, the model, which judges `on` from the
clouds, cannot tell that an object placed on the hidden part stands on the shelf. A cloud that
leaves less than HIDDEN_SHARE of its board uncovered is kept as observed, as the training data's
clouds were (the training camera sees all of a shelf but the strip behind its front edge). The
parts of the board near an object's cloud count as covered: under and behind objects the
training data's clouds had holes too.
"""

from __future__ import annotations

from typing import Final

import numpy as np

from p2p_tamp.perception.clouds import sample_points

#: Spacing (m) of the grid of candidate points on the board's top face.
GRID_STEP: Final = 0.005
#: A grid point this close (m) to a point of the cloud in xy is covered by it: 128 FPS points on
#: a shelf board lie about 2 cm apart.
COVER_RADIUS: Final = 0.03
#: Least share of the board uncovered for the cloud to be completed.
HIDDEN_SHARE: Final = 0.2


def hidden_top(
    points: np.ndarray, low: np.ndarray, high: np.ndarray, objects: np.ndarray
) -> tuple[np.ndarray, float]:
    """Grid points (N, 2) of the board's top face with xy corners `low`, `high` (2,) farther
    than COVER_RADIUS in xy from every point of its cloud `points` (P, 3) and of the objects'
    clouds `objects` (Q, 3), and their share of the grid."""
    xs = np.arange(low[0] + GRID_STEP / 2, high[0], GRID_STEP)
    ys = np.arange(low[1] + GRID_STEP / 2, high[1], GRID_STEP)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
    seen = np.concatenate([points[:, :2], objects[:, :2]])
    nearest = np.linalg.norm(grid[:, None, :] - seen[None], axis=-1).min(1)
    hidden = grid[nearest > COVER_RADIUS]
    return hidden, len(hidden) / max(len(grid), 1)


def complete_surface(
    points: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    objects: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """`points` (P, 3), world frame, of a board whose footprint the map gives as `low`, `high`
    (2,), completed on its top face (the cloud's highest z) where the view hides it and no
    object's cloud (`objects`, (Q, 3)) stands; the same array when less than HIDDEN_SHARE of
    the board is hidden. Returns (P, 3) float32."""
    hidden, share = hidden_top(points, low, high, objects)
    if share < HIDDEN_SHARE:
        return points
    top = np.full((len(hidden), 1), points[:, 2].max())
    union = np.concatenate([points, np.concatenate([hidden, top], 1)]).astype(np.float32)
    return sample_points(union, len(points), rng)


def surface_cloud(
    low: np.ndarray, high: np.ndarray, top: float, count: int, rng: np.random.Generator
) -> np.ndarray:
    """A cloud (count, 3) float32 of a board no segment shows, from the map alone: its top face
    (xy corners `low`, `high` (2,), height `top`, world frame, metres) on a GRID_STEP grid,
    sampled by farthest-point sampling."""
    xs = np.arange(low[0] + GRID_STEP / 2, high[0], GRID_STEP)
    ys = np.arange(low[1] + GRID_STEP / 2, high[1], GRID_STEP)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
    face = np.concatenate([grid, np.full((len(grid), 1), top)], 1).astype(np.float32)
    return sample_points(face, count, rng)
