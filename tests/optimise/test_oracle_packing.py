"""The oracle's first candidates: a joint packing, on the true shapes with orientations kept, of
everything a skeleton places on a map surface (`planner.oracle._joint_packing`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from functools import cache

import numpy as np
import pytest
import torch

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.optimise.oracle import BOUNDS_SLACK, _joint_packing
from p2p_tamp.optimise.problem import StepSpec, build_problem
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import PlanningProblem, load_planning_problem
from p2p_tamp.sim.environment import SHELF_LOW, environment_parts
from p2p_tamp.sim.geometry import FclBody, body_distance, object_pieces, world_aabbs
from p2p_tamp.sim.packing import PLACE_CLEARANCE, STRUCTURE_CLEARANCE, pack_on_shelf
from p2p_tamp.sim.robot import SimRobot, scene_map
from p2p_tamp.sim.scene import Scene, SceneObject
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact, GroundAction, Skeleton
from p2p_tamp.translate import world_bounds
from p2p_tamp.vocabulary import MAX_PARAMETERS
from tests.conftest import PROBLEMS

# mug_1, cylinder_1, cylinder_2, cup_1 on the table; goal: all four on shelf_low.
PACKING = PROBLEMS / "test" / "packing" / "packing-4-0.pddl"
NAMES = ("mug_1", "cylinder_1", "cylinder_2", "cup_1")


@cache
def problem() -> PlanningProblem:
    return load_planning_problem(PACKING)


@cache
def the_scene() -> Scene:
    return load_problem_scene(PACKING)


def facts() -> set[Fact]:
    """The true facts of the scene (what the oracle reads off the world)."""
    return set(problem().true_geometric_facts())


def skeleton(*moves: tuple[str, str, str]) -> Skeleton:
    """pick(o, source), place(o, target) for each (o, source, target)."""
    return Skeleton(
        tuple(
            a
            for o, source, target in moves
            for a in (GroundAction("pick", (o, source)), GroundAction("place", (o, target)))
        )
    )


def steps_of(plan: Skeleton, p: PlanningProblem | None = None) -> tuple[StepSpec, ...]:
    """StepSpecs with the bindings' bounds around each target's centre, from the map or the
    scene (no detection)."""
    p = p or problem()
    fixed = scene_map(the_scene()).centres()
    centres = {**fixed, **{o.name: o.position for o in the_scene().objects}}
    specs = []
    for step in p.bindings.to_primitives(plan):
        frames = [q.frame for q in step.parameters]
        centre = np.asarray(centres[step.target][:2]) if step.target in centres else None
        low, high = world_bounds(
            frames, [q.low for q in step.parameters], [q.high for q in step.parameters], centre
        )
        specs.append(
            StepSpec(step.primitive, step.object, step.target, low, high, len(frames), None)
        )
    return tuple(specs)


def goal_steps() -> tuple[StepSpec, ...]:
    return steps_of(skeleton(*((n, "table", SHELF_LOW) for n in NAMES)))


def packed(scene: Scene, steps: Sequence[StepSpec], known: set[Fact]) -> dict[int, np.ndarray]:
    return _joint_packing(scene, tuple(steps), known, np.random.default_rng(0))


def shelf_box(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    shelf = {p.name: p for p in environment_parts(scene.environment)}[SHELF_LOW]
    return (
        np.subtract(shelf.origin, np.divide(shelf.size, 2)),
        np.add(shelf.origin, np.divide(shelf.size, 2)),
    )


def body_at(obj: SceneObject, xy: Sequence[float] | np.ndarray, top: float) -> FclBody:
    """`obj` with its own orientation at (x, y), standing on a surface whose top is `top`."""
    placed = FclBody.build(object_pieces(obj.cls, obj.size, obj.mesh))
    placed.set_pose(
        np.array([xy[0], xy[1], top + obj.size[2] / 2 + PLACE_CLEARANCE]),
        np.asarray(obj.orientation),
    )
    return placed


def assert_within(params: np.ndarray, step: StepSpec) -> None:
    assert params.shape == (MAX_PARAMETERS,)
    low, high = step.low - BOUNDS_SLACK, step.high + BOUNDS_SLACK
    assert np.all(params >= low) and np.all(params <= high), (step, params)
    assert np.all(params[step.dims :] == 0.0)


def test_every_place_step_gets_a_joint_packing_over_the_shelf() -> None:
    scene = the_scene()
    steps = goal_steps()
    out = packed(scene, steps, facts())
    assert sorted(out) == [0, 1, 2, 3]
    lo, hi = shelf_box(scene)
    bodies = {}
    for t, step in enumerate(steps):
        obj = scene.object(step.obj)
        xy = out[t][:2]
        assert_within(out[t], step)
        # the object's footprint, in its own orientation, lies over shelf_low
        a_lo, a_hi = world_aabbs(
            np.array([[*xy, 0.0]]), np.asarray(obj.orientation)[None], np.asarray(obj.size)[None]
        )
        assert np.all(a_lo[0, :2] >= lo[:2]) and np.all(a_hi[0, :2] <= hi[:2]), step
        bodies[step.obj] = body_at(obj, xy, hi[2])
    # jointly: no two of them overlap
    for i, a in enumerate(NAMES):
        for b in NAMES[:i]:
            assert body_distance(bodies[a], bodies[b]) > 0, (a, b)
    # it is the packing search's, orientations kept
    packing = pack_on_shelf(scene, NAMES, keep_orientation=True)
    assert packing is not None
    by_name = {p.name: p.position[:2] for p in packing}
    for t, step in enumerate(steps):
        np.testing.assert_allclose(out[t][:2], by_name[step.obj], atol=1e-6)


def test_only_the_last_placement_of_an_object_on_a_surface_gets_one() -> None:
    steps = steps_of(
        skeleton(
            ("mug_1", "table", SHELF_LOW),
            ("cup_1", "table", SHELF_LOW),
            ("mug_1", SHELF_LOW, SHELF_LOW),
        )
    )
    out = packed(the_scene(), steps, facts())
    assert sorted(out) == [1, 2]


def test_placements_onto_a_movable_or_into_the_bin_get_none() -> None:
    steps = steps_of(skeleton(("cylinder_2", "table", "cup_1"), ("mug_1", "table", SHELF_LOW)))
    steps += steps_of(
        Skeleton(
            (
                GroundAction("pick", ("cylinder_1", "table")),
                GroundAction("toss", ("cylinder_1", "bin_1")),
            )
        )
    )
    assert [(s.primitive, s.target) for s in steps] == [
        ("pick_and_place", "cup_1"),
        ("pick_and_place", SHELF_LOW),
        ("pick_and_toss", "bin_1"),
    ]
    out = packed(the_scene(), steps, facts())
    assert sorted(out) == [1]
    assert_within(out[1], steps[1])


def test_a_packing_outside_the_steps_bounds_is_left_out() -> None:
    steps = list(goal_steps())
    full = packed(the_scene(), steps, facts())
    # cup_1's bounds shrunk to a strip in front of where the packing puts it, beyond the slack
    t = NAMES.index("cup_1")
    high = steps[t].high.copy()
    high[1] = full[t][1] - BOUNDS_SLACK - 0.01
    steps[t] = replace(steps[t], high=high)
    out = packed(the_scene(), steps, facts())
    assert sorted(out) == [i for i in range(4) if i != t]
    for i in out:
        np.testing.assert_array_equal(out[i], full[i])  # the others keep their places


@pytest.mark.sim
def test_objects_that_stay_on_the_surface_are_obstacles() -> None:
    scene = the_scene()
    _, hi = shelf_box(scene)
    others = NAMES[:3]
    free = pack_on_shelf(scene, others, keep_orientation=True)
    assert free is not None
    # cup_1 stands on shelf_low where the packing of the other three puts the first of them
    cup = scene.object("cup_1")
    cup = replace(cup, position=(*free[0].position[:2], hi[2] + cup.size[2] / 2 + PLACE_CLEARANCE))
    crowded = scene.with_object(cup)
    with World(crowded) as world:
        true = set(world.pddl_facts())
    assert Fact("on", ("cup_1", SHELF_LOW)) in true
    steps = steps_of(skeleton(*((n, "table", SHELF_LOW) for n in others)))
    out = packed(crowded, steps, true)
    assert sorted(out) == [0, 1, 2]
    cup_body = body_at(cup, cup.position[:2], hi[2])
    for t, step in enumerate(steps):
        assert_within(out[t], step)
        placed = body_at(crowded.object(step.obj), out[t][:2], hi[2])
        assert body_distance(placed, cup_body) >= STRUCTURE_CLEARANCE - 1e-6, step.obj
    # not told that cup_1 is on the shelf, the packing runs through it
    blind = packed(crowded, steps, true - {Fact("on", ("cup_1", SHELF_LOW))})
    through = [
        body_distance(body_at(crowded.object(s.obj), blind[t][:2], hi[2]), cup_body)
        for t, s in enumerate(steps)
    ]
    assert min(through) < 0
    # and an object the skeleton moves is no obstacle, though it stands on the surface now
    again = steps_of(
        skeleton(*((n, "table", SHELF_LOW) for n in others), ("cup_1", SHELF_LOW, SHELF_LOW))
    )
    assert sorted(packed(crowded, again, true)) == [0, 1, 2, 3]


@pytest.mark.sim
def test_every_place_step_of_the_planners_own_problem_gets_a_candidate() -> None:
    torch.set_num_threads(1)
    p = problem()
    planner = Planner(PlannerConfig(method="oracle"), PROBLEMS.parent / "learned_models")
    with SimRobot(the_scene()) as robot:
        observation = robot.observe()
        true = set(robot.world.pddl_facts())
    detection = planner.detect(p, observation, seed=0)
    primitives = p.bindings.to_primitives(skeleton(*((n, "table", SHELF_LOW) for n in NAMES)))
    movable, _ = p.types_of(detection.names)
    opt = build_problem(
        detection, primitives, sorted(p.task.goal().facts), planner.thresholds, movable,
        observation.scene_map.centres(), observation.scene_map.shelf_footprints(),
    )  # fmt: skip
    out = packed(the_scene(), opt.steps, true)
    for t in out:
        assert_within(out[t], opt.steps[t])
    assert sorted(out) == [0, 1, 2, 3]
