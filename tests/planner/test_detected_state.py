"""The state the proposers plan from: without feasibility facts (Points2Plans−Feasibility) it has
no Blocking; the map's support facts now also cover segmented surfaces (a shelf) when an object's
support was not detected."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
import pytest
import torch

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.detect.detector import Detection
from p2p_tamp.detect.state import likeliest_support, map_support_facts
from p2p_tamp.perception.scene_map import SceneMap
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import PlanningProblem, load_planning_problem
from p2p_tamp.sim.environment import SHELF_LOW, TABLE
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.sim.scene import Scene
from p2p_tamp.symbolic.records import Fact, SymbolicState
from tests.conftest import PROBLEMS

pytestmark = pytest.mark.sim

ROOT = PROBLEMS.parent
# cup_1 at the back of shelf_low, behind box_1 and cylinder_1 (which also blocks box_1).
RETRIEVAL = PROBLEMS / "test" / "retrieval" / "retrieval-3-0.pddl"
# mug_1, cylinder_1, cylinder_2, cup_1 on the table.
PACKING = PROBLEMS / "test" / "packing" / "packing-4-0.pddl"


@pytest.fixture(scope="module", autouse=True)
def _one_thread() -> Iterator[None]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the machine's cores are shared
    yield
    torch.set_num_threads(threads)


@dataclass(frozen=True)
class Seen:
    problem: PlanningProblem
    scene: Scene
    scene_map: SceneMap
    detection: Detection
    default: SymbolicState
    without_feasibility: SymbolicState

    @property
    def facts(self) -> set[Fact]:
        return {f.fact for f in self.detection.facts}

    @property
    def points(self) -> np.ndarray:
        return self.detection.scene.points[0].numpy()

    @property
    def present(self) -> np.ndarray:
        return self.detection.scene.mask[0].numpy()

    def map_facts(self, points: np.ndarray, present: np.ndarray, facts: set[Fact]) -> set[Fact]:
        names, objects = self.detection.names, self.problem.task.objects()
        return map_support_facts(names, points, present, self.scene_map, objects, facts)


def seen(path: str, method: str = "points2plans") -> Seen:
    planner = Planner(PlannerConfig(method=method), ROOT / "learned_models")
    ablated = Planner(
        PlannerConfig(method=method, feasibility_facts=False), ROOT / "learned_models"
    )
    problem, scene = load_planning_problem(path), load_problem_scene(path)
    with SimRobot(scene) as robot:
        observation, truth = robot.observe(), robot.truth()
    detection, default = planner.estimate(problem, observation, truth=truth)
    _, without = ablated.estimate(problem, observation, truth=truth)
    return Seen(problem, scene, observation.scene_map, detection, default, without)


@pytest.fixture(scope="module")
def retrieval() -> Seen:
    return seen(str(RETRIEVAL))


@pytest.fixture(scope="module")
def packing() -> Seen:
    return seen(str(PACKING))


def blocking(state: SymbolicState) -> set[Fact]:
    return {f for f in state.facts if f.predicate == "blocking"}


# ----------------------------------------------------------------------------- feasibility facts
def test_the_default_state_has_the_detected_blocking_facts(retrieval: Seen) -> None:
    assert blocking(retrieval.default) == {
        Fact("blocking", ("box_1", "cup_1")),
        Fact("blocking", ("cylinder_1", "box_1")),
        Fact("blocking", ("cylinder_1", "cup_1")),
    }


def test_without_feasibility_facts_the_state_has_no_blocking(retrieval: Seen) -> None:
    assert blocking(retrieval.without_feasibility) == set()
    # everything else is kept: supports, static facts
    assert retrieval.without_feasibility.facts == retrieval.default.facts - blocking(
        retrieval.default
    )
    assert retrieval.problem.static_facts() <= retrieval.without_feasibility.facts
    assert Fact("on", ("cup_1", SHELF_LOW)) in retrieval.without_feasibility.facts


def test_without_feasibility_facts_the_oracle_state_has_no_blocking() -> None:
    oracle = seen(str(RETRIEVAL), method="oracle")
    assert blocking(oracle.default)  # the true facts do have Blocking
    assert blocking(oracle.without_feasibility) == set()


# ----------------------------------------------------------------------------- map support facts
@pytest.mark.parametrize(
    ("name", "surface"),
    [("retrieval", SHELF_LOW), ("packing", TABLE)],
)
def test_a_missing_support_comes_back_from_the_map(
    name: str, surface: str, request: pytest.FixtureRequest
) -> None:
    s: Seen = request.getfixturevalue(name)
    names = s.detection.names
    assert surface in names and s.present[names.index(surface)]  # a segmented surface
    supports = sorted(f for f in s.facts if f.predicate == "on" and f.args[1] == surface)
    assert len(supports) == len(s.scene.objects)  # every object's support was detected
    for support in supports:
        facts = s.facts - {support}
        got = s.map_facts(s.points, s.present, facts)
        assert got == {support}, support


def test_the_map_adds_nothing_where_supports_were_detected(retrieval: Seen) -> None:
    s = retrieval
    assert s.map_facts(s.points, s.present, s.facts) == set()


def test_the_map_gives_supports_only_to_present_movables(retrieval: Seen) -> None:
    s = retrieval
    names = s.detection.names
    facts = {f for f in s.facts if f.predicate != "on"}  # no support detected at all
    got = s.map_facts(s.points, s.present, facts)
    assert got == {Fact("on", (o.name, SHELF_LOW)) for o in s.scene.objects}
    absent = s.present.copy()
    absent[names.index("box_1")] = False
    got = s.map_facts(s.points, absent, facts)
    assert got == {Fact("on", (n, SHELF_LOW)) for n in ("cup_1", "cylinder_1")}


def test_the_map_needs_the_cloud_on_the_surface(retrieval: Seen) -> None:
    s = retrieval
    names = s.detection.names
    lifted = s.points.copy()
    lifted[names.index("cup_1"), :, 2] += 0.05  # its bottom 5 cm above the shelf's top
    facts = s.facts - {Fact("on", ("cup_1", SHELF_LOW))}
    assert s.map_facts(lifted, s.present, facts) == set()


# ----------------------------------------------------------------------------- likeliest support
def test_an_object_left_with_no_support_gets_its_likeliest(packing: Seen) -> None:
    """A movable object with no support above threshold (an eroded mask's sliver) gets the
    support the model finds most probable: here the table each was detected on. Objects with a
    support, and absent ones, get nothing."""
    s = packing
    objects = s.problem.task.objects()
    supports = {f for f in s.facts if f.predicate == "on"}
    assert len(supports) == len(s.scene.objects)
    assert likeliest_support(s.detection, objects, s.facts) == set()
    for support in sorted(supports):
        assert likeliest_support(s.detection, objects, s.facts - {support}) == {support}
    # with no support left at all, each object still gets its own
    assert likeliest_support(s.detection, objects, s.facts - supports) == supports
    names = s.detection.names
    hidden = replace(
        s.detection,
        scene=replace(s.detection.scene, mask=s.detection.scene.mask.clone()),
    )
    hidden.scene.mask[0, names.index("mug_1")] = False
    got = likeliest_support(hidden, objects, s.facts - supports)
    assert got == {f for f in supports if f.args[0] != "mug_1"}
