"""Geometric packing oracle: is there a collision-free placement of objects on a shelf?

Searches placements with the true shapes (python-fcl): objects are placed one by one, largest
footprint first, at the back-most then left-most free grid cell of the shelf (1 cm grid, two yaw
candidates), checking every other placed object, the shelf boards and the cupboard frame. Several
object orders are tried. A returned packing is a certificate that the packing task is solvable;
``None`` means this greedy search found none (not a proof that none exists).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np

from p2p_tamp.sim.environment import SHELF_LOW, environment_parts
from p2p_tamp.sim.geometry import FclBody, body_distance, object_pieces, quat_about_z, world_aabbs
from p2p_tamp.sim.scene import Scene, SceneObject

#: Grid step of candidate positions (m) and the free gap required between bodies (m).
GRID_STEP: Final = 0.01
CLEARANCE: Final = 0.003
#: Free gap required to the shelf boards and cupboard walls (m); smaller than PLACE_CLEARANCE so
#: the shelf an object stands on does not count as a collision.
STRUCTURE_CLEARANCE: Final = 0.001
#: Height above the shelf at which placements are tested (m): matches pick-and-place.
PLACE_CLEARANCE: Final = 0.002


#: A placed body with its world AABB corners.
_Placed = tuple[FclBody, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Placement:
    """Where the oracle puts one object: centre (x, y, z), world frame, and yaw (rad)."""

    name: str
    position: tuple[float, float, float]
    yaw: float


def pack_on_shelf(
    scene: Scene,
    names: tuple[str, ...] | None = None,
    *,
    surface: str = SHELF_LOW,
    orders: int = 6,
    rng: np.random.Generator | None = None,
    keep_orientation: bool = False,
    fixed: tuple[str, ...] = (),
) -> tuple[Placement, ...] | None:
    """A collision-free placement of ``names`` (default: every object) on ``surface``.

    Objects not being packed are ignored (they are assumed to be elsewhere), except those in
    ``fixed``, obstacles where they stand. keep_orientation: each object keeps its orientation
    (what pick-and-place does) instead of trying two axis-aligned yaws. Tries the
    largest-footprint-first order, then ``orders − 1`` random orders from ``rng``.
    """
    objs = [scene.object(n) for n in (names or tuple(o.name for o in scene.objects))]
    obstacles, lo, hi = _structure(scene, surface)
    for name in fixed:
        obj = scene.object(name)
        body = FclBody.build(object_pieces(obj.cls, obj.size, obj.mesh))
        body.set_pose(np.asarray(obj.position), np.asarray(obj.orientation))
        a_lo, a_hi = world_aabbs(
            np.asarray(obj.position)[None],
            np.asarray(obj.orientation)[None],
            np.asarray(obj.size)[None],
        )
        obstacles.append((body, a_lo[0], a_hi[0]))
    order = sorted(objs, key=lambda o: -o.size[0] * o.size[1])
    generator = rng if rng is not None else np.random.default_rng(0)
    for attempt in range(orders):
        if attempt > 0:
            order = [objs[i] for i in generator.permutation(len(objs))]
        result = _greedy(order, obstacles, lo, hi, keep_orientation)
        if result is not None:
            return result
    return None


def _structure(scene: Scene, surface: str) -> tuple[list[_Placed], np.ndarray, np.ndarray]:
    """The environment's fcl bodies (obstacles) and the box lo, hi of ``surface``'s board."""
    env = {p.name: p for p in environment_parts(scene.environment)}
    if surface not in env:
        raise ValueError(f"no surface {surface!r} in the scene")
    obstacles: list[_Placed] = []
    for part in env.values():
        body = FclBody.build(part.pieces)
        body.set_pose(np.asarray(part.origin), np.array([0.0, 0.0, 0.0, 1.0]))
        centre, extent = np.asarray(part.origin), np.asarray(part.size) / 2
        obstacles.append((body, centre - extent, centre + extent))
    shelf = env[surface]
    lo = np.asarray(shelf.origin) - np.asarray(shelf.size) / 2
    hi = np.asarray(shelf.origin) + np.asarray(shelf.size) / 2
    return obstacles, lo, hi


def pack_myopically(
    scene: Scene, rng: np.random.Generator, *, surface: str = SHELF_LOW, tries: int = 50
) -> tuple[Placement, ...] | None:
    """The myopic baseline the constrained-packing task is built to defeat: objects in scene order,
    each at a uniformly random collision-free spot on ``surface`` (``tries`` samples), without
    regard for the objects still to come. None when some object finds no room."""
    obstacles, lo, hi = _structure(scene, surface)
    placed: list[_Placed] = []
    out = []
    for obj in scene.objects:
        body = FclBody.build(object_pieces(obj.cls, obj.size, obj.mesh))
        z = hi[2] + obj.size[2] / 2 + PLACE_CLEARANCE
        for _ in range(tries):
            yaw = float(rng.choice((0.0, math.pi / 2)))
            quat = np.asarray(quat_about_z(yaw))
            half = world_aabbs(np.zeros((1, 3)), quat[None], np.asarray(obj.size)[None])[1][0]
            low, high = lo[:2] + half[:2] + CLEARANCE, hi[:2] - half[:2] - CLEARANCE
            if np.any(low > high):
                continue
            centre = np.array([*rng.uniform(low, high), z])
            body.set_pose(centre, quat)
            c_lo, c_hi = centre - half, centre + half
            if _collides(body, c_lo, c_hi, placed, CLEARANCE) or _collides(
                body, c_lo, c_hi, obstacles, STRUCTURE_CLEARANCE
            ):
                continue
            placed.append((body, c_lo, c_hi))
            out.append(Placement(obj.name, (float(centre[0]), float(centre[1]), z), yaw))
            break
        else:
            return None
    return tuple(out)


def _greedy(
    objs: list[SceneObject],
    obstacles: list[_Placed],
    lo: np.ndarray,
    hi: np.ndarray,
    keep_orientation: bool,
) -> tuple[Placement, ...] | None:
    placed: list[_Placed] = []
    out = []
    for obj in objs:
        body = FclBody.build(object_pieces(obj.cls, obj.size, obj.mesh))
        poses: tuple[tuple[float, np.ndarray], ...]
        if keep_orientation:
            quat = np.asarray(obj.orientation, float)
            yaw = math.atan2(
                2 * (quat[3] * quat[2] + quat[0] * quat[1]), 1 - 2 * (quat[1] ** 2 + quat[2] ** 2)
            )
            poses = ((yaw, quat),)
        else:
            poses = tuple((y, np.asarray(quat_about_z(y))) for y in (0.0, math.pi / 2))
        found = _place_one(obj, body, obstacles, placed, lo, hi, poses)
        if found is None:
            return None
        out.append(found)
    return tuple(out)


def _place_one(
    obj: SceneObject,
    body: FclBody,
    obstacles: list[_Placed],
    placed: list[_Placed],
    lo: np.ndarray,
    hi: np.ndarray,
    poses: tuple[tuple[float, np.ndarray], ...],
) -> Placement | None:
    """The back-most, then left-most free grid cell for ``obj`` in one of ``poses`` (yaw, quat)."""
    z = hi[2] + obj.size[2] / 2 + PLACE_CLEARANCE
    for yaw, quat in poses:
        _, a_hi = world_aabbs(np.zeros((1, 3)), quat[None], np.asarray(obj.size)[None])
        half = a_hi[0]
        xs = np.arange(lo[0] + half[0] + CLEARANCE, hi[0] - half[0] - CLEARANCE + 1e-9, GRID_STEP)
        ys = np.arange(hi[1] - half[1] - CLEARANCE, lo[1] + half[1] + CLEARANCE - 1e-9, -GRID_STEP)
        for y in ys:  # back first, so later objects are in front (as a robot would pack)
            for x in xs:
                centre = np.array([x, y, z])
                c_lo, c_hi = centre - half, centre + half
                body.set_pose(centre, quat)
                if _collides(body, c_lo, c_hi, placed, CLEARANCE) or _collides(
                    body, c_lo, c_hi, obstacles, STRUCTURE_CLEARANCE
                ):
                    continue
                placed.append((body, c_lo, c_hi))
                return Placement(obj.name, (float(x), float(y), float(z)), yaw)
    return None


def _collides(
    body: FclBody, lo: np.ndarray, hi: np.ndarray, others: list[_Placed], clearance: float
) -> bool:
    """Whether ``body`` (AABB lo, hi) comes closer than ``clearance`` to any of ``others``."""
    for other, o_lo, o_hi in others:
        overlap = np.all(lo < o_hi + clearance) and np.all(o_lo < hi + clearance)
        if overlap and body_distance(body, other) < clearance:
            return True
    return False
