"""pack_on_shelf with keep_orientation (each object keeps its own yaw, as pick-and-place does) and
with fixed obstacles (objects that stay where they stand), checked on the true shapes."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.sim.environment import SHELF_LOW, environment_parts
from p2p_tamp.sim.geometry import FclBody, body_distance, object_pieces, quat_about_z, world_aabbs
from p2p_tamp.sim.packing import (
    CLEARANCE,
    PLACE_CLEARANCE,
    STRUCTURE_CLEARANCE,
    Placement,
    pack_on_shelf,
)
from p2p_tamp.sim.scene import Scene, SceneObject
from tests.conftest import PROBLEMS

# Every object of these scenes stands on the table at some yaw about z.
SCENES = ("packing-3-0", "packing-4-0", "packing-5-0", "packing-6-0")


@cache
def scene(name: str) -> Scene:
    return load_problem_scene(PROBLEMS / "test" / "packing" / f"{name}.pddl")


def own_yaw(obj: SceneObject) -> float:
    x, y, z, w = obj.orientation
    assert abs(x) < 1e-9 and abs(y) < 1e-9, "a rotation about z only"
    return 2 * math.atan2(z, w)


def same_angle(a: float, b: float) -> bool:
    # the scenes' quaternions are rounded to 1e-6, so not exactly unit
    return abs(math.remainder(a - b, 2 * math.pi)) < 1e-5


def body(obj: SceneObject, position: tuple[float, float, float], quat: np.ndarray) -> FclBody:
    placed = FclBody.build(object_pieces(obj.cls, obj.size, obj.mesh))
    placed.set_pose(np.asarray(position), quat)
    return placed


def placed_bodies(s: Scene, packing: tuple[Placement, ...], keep: bool) -> dict[str, FclBody]:
    out = {}
    for p in packing:
        obj = s.object(p.name)
        quat = np.asarray(obj.orientation) if keep else np.asarray(quat_about_z(p.yaw))
        out[p.name] = body(obj, p.position, quat)
    return out


def assert_on_the_shelf_without_collisions(
    s: Scene, packing: tuple[Placement, ...], keep: bool
) -> None:
    parts = {p.name: p for p in environment_parts(s.environment)}
    shelf = parts[SHELF_LOW]
    lo = np.subtract(shelf.origin, np.divide(shelf.size, 2))
    hi = np.add(shelf.origin, np.divide(shelf.size, 2))
    bodies = placed_bodies(s, packing, keep)
    for p in packing:
        obj = s.object(p.name)
        quat = np.asarray(obj.orientation) if keep else np.asarray(quat_about_z(p.yaw))
        a_lo, a_hi = world_aabbs(
            np.asarray(p.position)[None], quat[None], np.asarray(obj.size)[None]
        )
        # over the board, just above its top
        assert np.all(a_lo[0, :2] >= lo[:2]) and np.all(a_hi[0, :2] <= hi[:2]), p
        assert p.position[2] == pytest.approx(hi[2] + obj.size[2] / 2 + PLACE_CLEARANCE)
        # clear of the shelves, the cupboard frame and the table
        for part in parts.values():
            structure = FclBody.build(part.pieces)
            structure.set_pose(np.asarray(part.origin), np.array([0.0, 0.0, 0.0, 1.0]))
            assert body_distance(bodies[p.name], structure) > 0, (p.name, part.name)
    names = [p.name for p in packing]
    for i, a in enumerate(names):
        for b in names[:i]:
            assert body_distance(bodies[a], bodies[b]) >= CLEARANCE - 1e-6, (a, b)


@pytest.mark.parametrize("name", SCENES)
def test_keep_orientation_packs_every_object_at_its_own_yaw(name: str) -> None:
    s = scene(name)
    packing = pack_on_shelf(s, keep_orientation=True, rng=np.random.default_rng(0))
    assert packing is not None
    assert sorted(p.name for p in packing) == sorted(o.name for o in s.objects)
    yaws = {p.name: p.yaw for p in packing}
    assert not all(same_angle(y, 0.0) or same_angle(y, math.pi / 2) for y in yaws.values())
    for obj in s.objects:
        assert same_angle(yaws[obj.name], own_yaw(obj)), obj.name
    assert_on_the_shelf_without_collisions(s, packing, keep=True)


@pytest.mark.parametrize("name", SCENES)
def test_default_packing_tries_only_the_two_axis_aligned_yaws(name: str) -> None:
    s = scene(name)
    packing = pack_on_shelf(s, rng=np.random.default_rng(0))
    assert packing is not None
    assert all(p.yaw in (0.0, math.pi / 2) for p in packing)
    assert_on_the_shelf_without_collisions(s, packing, keep=False)


def test_a_subset_with_keep_orientation() -> None:
    s = scene("packing-5-0")
    names = (s.objects[1].name, s.objects[3].name)
    packing = pack_on_shelf(s, names, keep_orientation=True)
    assert packing is not None and {p.name for p in packing} == set(names)
    for p in packing:
        assert same_angle(p.yaw, own_yaw(s.object(p.name)))


def test_a_fixed_object_is_an_obstacle_where_it_stands() -> None:
    s = scene("packing-4-0")
    others = ("mug_1", "cylinder_1", "cylinder_2")
    free = pack_on_shelf(s, others, keep_orientation=True)
    assert free is not None
    # cup_1 stands on the low shelf where the free packing puts the first object
    shelf = {p.name: p for p in environment_parts(s.environment)}[SHELF_LOW]
    cup = s.object("cup_1")
    top = shelf.origin[2] + shelf.size[2] / 2
    x, y, _ = free[0].position
    cup = replace(cup, position=(x, y, top + cup.size[2] / 2 + PLACE_CLEARANCE))
    crowded = s.with_object(cup)
    cup_body = body(cup, cup.position, np.asarray(cup.orientation))
    # without it as an obstacle, the same packing runs through it
    unaware = pack_on_shelf(crowded, others, keep_orientation=True)
    assert unaware == free
    assert (
        min(body_distance(b, cup_body) for b in placed_bodies(crowded, unaware, True).values()) < 0
    )
    packing = pack_on_shelf(crowded, others, keep_orientation=True, fixed=("cup_1",))
    assert packing is not None and sorted(p.name for p in packing) == sorted(others)
    assert_on_the_shelf_without_collisions(crowded, packing, keep=True)
    # a fixed object keeps the gap of the structure around it
    for name, placed in placed_bodies(crowded, packing, True).items():
        assert body_distance(placed, cup_body) >= STRUCTURE_CLEARANCE - 1e-6, name
