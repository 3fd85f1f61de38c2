"""Scenes at rest: `unsettled` names what falls, tips or slides when a world is left alone, and the
catalogue's check that the camera sees every object not shut in a closed drawer."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.data.problems import _compact_scene_json, _observable_at_rest, scene_path_for
from p2p_tamp.sim.scene import Scene, SceneObject, load_scene
from p2p_tamp.sim.world import World
from tests.conftest import PROBLEMS

pytestmark = pytest.mark.sim

PACKING = scene_path_for(PROBLEMS / "test" / "packing" / "packing-4-0.pddl")  # all on the table
# mesh_1 and box_1 shut in the closed drawer_1: the camera sees neither.
DRAWER = scene_path_for(PROBLEMS / "test" / "drawer" / "drawer-2-10.pddl")


@cache
def scene() -> Scene:
    return load_scene(PACKING)


def moved(name: str, dz: float = 0.0, *, x: float | None = None, y: float | None = None) -> Scene:
    obj = scene().object(name)
    px, py, pz = obj.position
    position = (px if x is None else x, py if y is None else y, pz + dz)
    return scene().with_object(replace(obj, position=position))


def tilted(obj: SceneObject, degrees: float) -> SceneObject:
    """`obj` turned about its own x axis, lifted so it clears the table."""
    s, c = math.sin(math.radians(degrees) / 2), math.cos(math.radians(degrees) / 2)
    x, y, z, w = obj.orientation
    quat = (c * x + s * w, c * y + s * z, c * z - s * y, c * w - s * x)  # q ⊗ (s, 0, 0, c)
    px, py, pz = obj.position
    return replace(obj, orientation=quat, position=(px, py, pz + obj.size[2] / 3))


def seen(world: World) -> dict[str, bool]:
    clouds = world.observe(np.random.default_rng(0), on_empty="flag")
    return dict(zip(clouds.names, (bool(v) for v in clouds.valid), strict=True))


def write(tmp_path: Path, s: Scene) -> Path:
    path = tmp_path / "changed.scene.json"
    path.write_text(_compact_scene_json(s))
    return path


# ----------------------------------------------------------------------------- unsettled
def test_a_shipped_scene_is_at_rest() -> None:
    with World(scene()) as world:
        before = world.poses().copy()
        assert world.unsettled() == ()
        np.testing.assert_allclose(world.poses()[:, :3], before[:, :3], atol=0.01)


def test_an_object_in_mid_air_is_unsettled() -> None:
    with World(moved("mug_1", 0.1)) as world:
        assert world.unsettled() == ("mug_1",)


def test_a_tilted_object_is_unsettled() -> None:
    cylinder = scene().object("cylinder_1")
    with World(scene().with_object(tilted(cylinder, 45.0)), validate=False) as world:
        assert world.unsettled() == ("cylinder_1",)


def test_unsettled_names_every_object_that_moves() -> None:
    lifted = moved("mug_1", 0.1)
    lifted = lifted.with_object(replace(lifted.object("cup_1"), position=(0.3, -0.3, 0.3)))
    with World(lifted) as world:
        assert sorted(world.unsettled()) == ["cup_1", "mug_1"]


# ----------------------------------------------------------------------------- catalogue check
@pytest.mark.parametrize("path", [PACKING, DRAWER], ids=lambda p: p.name)
def test_shipped_scenes_are_observable_and_at_rest(path: Path) -> None:
    assert _observable_at_rest(path)


def test_objects_shut_in_a_closed_drawer_may_be_unseen() -> None:
    with World(load_scene(DRAWER)) as world:
        assert not seen(world)["mesh_1"] and not seen(world)["box_1"]
    assert _observable_at_rest(DRAWER)


def test_an_object_hidden_behind_the_cupboard_is_refused(tmp_path: Path) -> None:
    hidden = moved("cylinder_2", x=0.0, y=0.32)  # on the table, behind the cupboard's back
    with World(hidden) as world:
        assert not seen(world)["cylinder_2"]
        assert world.unsettled() == ()  # at rest: it is refused for being unseen
    assert not _observable_at_rest(write(tmp_path, hidden))


def test_an_object_under_the_table_is_refused(tmp_path: Path) -> None:
    assert not _observable_at_rest(write(tmp_path, moved("mug_1", -0.3)))


def test_a_scene_not_at_rest_is_refused(tmp_path: Path) -> None:
    lifted = moved("mug_1", 0.1)
    with World(lifted) as world:
        assert all(seen(world)[o.name] for o in lifted.objects)  # seen: refused for falling
    assert not _observable_at_rest(write(tmp_path, lifted))
    assert _observable_at_rest(write(tmp_path, scene()))  # the same writer, the scene unchanged
