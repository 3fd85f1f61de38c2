"""Scene generators per task family and the packing oracle."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from p2p_tamp.sim.generate import GENERALIZATION_SHIFTS, TASKS, SceneShift, random_scene
from p2p_tamp.sim.geometry import quat_about_z
from p2p_tamp.sim.packing import pack_on_shelf
from p2p_tamp.sim.scene import Scene, validate_scene
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import MAX_OBJECTS


@pytest.mark.parametrize("task", TASKS)
def test_generators_are_valid_and_deterministic(task: str) -> None:
    for n in (2, 4):
        scene = random_scene(task, n, np.random.default_rng(n))
        validate_scene(scene)
        assert len(scene.objects) == n
        assert scene == random_scene(task, n, np.random.default_rng(n))
        assert Scene.from_json(scene.to_json()) == scene


def test_unknown_task_and_bad_count_are_refused() -> None:
    with pytest.raises(ValueError, match="known: packing"):
        random_scene("stacking", 2, np.random.default_rng(0))
    with pytest.raises(ValueError, match="n_objects"):
        random_scene("retrieval", 1, np.random.default_rng(0))


@pytest.mark.sim
@pytest.mark.parametrize("n", [1, 6])
def test_packing_is_tight_and_the_oracle_certifies_it(n: int) -> None:
    scene = random_scene("packing", n, np.random.default_rng(3))
    cup = scene.environment.cupboard
    assert cup is not None
    with World(scene) as world:
        assert len(world.object_names) <= MAX_OBJECTS
        assert all(f.args[1] == "table" for f in world.pddl_facts() if f.predicate == "on")
    packing = pack_on_shelf(scene)
    assert packing is not None and len(packing) == n
    footprint = sum(o.size[0] * o.size[1] for o in scene.objects)
    widest = max(max(o.size[:2]) for o in scene.objects)
    # Genuinely constrained: the footprints cover ≥ 35 % of the board, or the board is only
    # 4 cm wider than the object (one object).
    assert footprint >= 0.35 * cup.width * cup.depth - 1e-9 or cup.width <= widest + 0.04 + 1e-9
    # Teleporting every object to the oracle's placement gives a collision-free, stable shelf.
    placed = tuple(
        replace(scene.object(p.name), position=p.position, orientation=quat_about_z(p.yaw))
        for p in packing
    )
    packed = replace(scene, objects=placed)
    validate_scene(packed)
    with World(packed) as world:
        on = {f.args for f in world.pddl_facts() if f.predicate == "on"}
    assert on == {(o.name, "shelf_low") for o in scene.objects}
    # A board too small for the footprints' total area has no packing.
    small = replace(cup, width=0.95 * footprint / cup.depth)
    narrow = replace(scene, environment=replace(scene.environment, cupboard=small))
    assert pack_on_shelf(narrow, orders=2) is None


@pytest.mark.sim
def test_retrieval_target_is_blocked_by_every_blocker() -> None:
    for seed in range(3):
        scene = random_scene("retrieval", 4, np.random.default_rng(seed))
        target = scene.objects[0].name
        with World(scene) as world:
            facts = world.pddl_facts()
        blockers = {f.args[0] for f in facts if f.predicate == "blocking" and f.args[1] == target}
        assert blockers == {o.name for o in scene.objects[1:]}


@pytest.mark.sim
def test_multi_retrieval_has_an_object_inside_a_bowl_in_the_cupboard() -> None:
    scene = random_scene("multi-retrieval", 3, np.random.default_rng(0))
    with World(scene) as world:
        facts = world.pddl_facts()
    bowl, item = scene.objects[0].name, scene.objects[1].name
    assert Fact("inside", (item, bowl)) in facts
    assert Fact("blocking", (bowl, item)) in facts
    assert Fact("on", (bowl, "shelf_low")) in facts


@pytest.mark.sim
def test_drawer_scenes_hold_objects_in_the_drawer() -> None:
    scene = random_scene("drawer", 3, np.random.default_rng(1))
    with World(scene) as world:
        facts = world.pddl_facts()
    assert any(f.predicate == "inside" and f.args[1] == "drawer_1" for f in facts)
    assert any(f.predicate in ("opened", "closed") for f in facts)


def test_each_generalization_shift_changes_only_what_it_names() -> None:
    def draw(shift: SceneShift | None) -> Scene:
        return random_scene("packing", 4, np.random.default_rng(0), shift)  # first draws fit

    base = draw(None)
    assert draw(SceneShift()) == base  # the identity shift makes the training scene, draw for draw
    cup = base.environment.cupboard
    assert cup is not None and base.camera is not None
    for name, shift in GENERALIZATION_SHIFTS.items():
        scene = draw(shift)
        validate_scene(scene, name)
        assert pack_on_shelf(scene) is not None, name  # still a solvable packing
        shifted = scene.environment.cupboard
        assert shifted is not None and scene.camera is not None
        if name == "sizes":
            assert all(
                s == pytest.approx(1.3 * b)
                for o, p in zip(scene.objects, base.objects, strict=True)
                for s, b in zip(o.size, p.size, strict=True)
            )
        if name == "views":
            assert scene.camera.eye != base.camera.eye and scene.camera.target == base.camera.target
        else:
            assert scene.camera.eye[2] - scene.camera.target[2] == pytest.approx(
                base.camera.eye[2] - base.camera.target[2]
            )
        if name == "environments":
            assert 0.42 <= shifted.low_height <= 0.48 and 0.40 <= shifted.depth <= 0.45
            assert shifted.high_height - shifted.low_height == pytest.approx(
                cup.high_height - cup.low_height
            )
        elif name != "shapes":  # other meshes take other draws
            assert (shifted.low_height, shifted.depth) == (cup.low_height, cup.depth)
        if name == "shapes":
            assert {o.cls for o in scene.objects} == {"mesh"}
            assert {o.mesh for o in scene.objects} <= {"bunny.obj", "stone.obj"}
        if name == "poses":
            nearest = min(o.position[1] for o in scene.objects)
            assert nearest < shifted.front_y - 0.4  # nearer the camera than training places
    with pytest.raises(ValueError, match="packing only"):
        random_scene("retrieval", 3, np.random.default_rng(0), SceneShift(size_scale=1.3))


def test_a_larger_image_changes_only_the_cameras_pixels() -> None:
    """`p2p make-problems --image-size 512`: scene k of the split, seen in 512 × 512 pixels."""
    base = random_scene("packing", 4, np.random.default_rng(3))
    large = random_scene("packing", 4, np.random.default_rng(3), SceneShift(image_size=512))
    assert base.camera is not None and large.camera is not None
    assert (base.camera.width, large.camera.width, large.camera.height) == (256, 512, 512)
    assert replace(large, camera=replace(large.camera, width=256, height=256)) == base
    with pytest.raises(ValueError, match="image_size"):
        SceneShift(image_size=8)


def test_a_tighter_packing_covers_more_of_the_shelf() -> None:
    """`p2p make-problems --packing-fill 0.55 0.65 --shelf-depth 0.2 0.24`: shelves the objects
    cover more of (the board is never narrower than the widest object + 4 cm, hence the
    shallower shelf), each with a certified packing."""

    def fill(scene: Scene) -> float:
        cup = scene.environment.cupboard
        assert cup is not None
        return sum(o.size[0] * o.size[1] for o in scene.objects) / (cup.width * cup.depth)

    shift = SceneShift(shelf_depth=(0.2, 0.24), packing_fill=(0.55, 0.65))
    base, tight = [], []
    for seed in range(4):
        base.append(fill(random_scene("packing", 4, np.random.default_rng(seed))))
        scene = random_scene("packing", 4, np.random.default_rng(seed), shift)
        assert pack_on_shelf(scene) is not None
        tight.append(fill(scene))
    assert np.mean(tight) > np.mean(base) + 0.1
    with pytest.raises(ValueError, match="packing_fill"):
        SceneShift(packing_fill=(0.7, 0.6))
