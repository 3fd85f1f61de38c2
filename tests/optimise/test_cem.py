"""CEM over the shipped delta model on a real benchmark scene (packing-1-0: mug_1 from the table
to shelf_low), detected through `Planner.detect`."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
import pytest
import torch

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.detect.detector import Detection
from p2p_tamp.optimise.cem import CemConfig, OptimiseResult, OptimiseStatus, optimise
from p2p_tamp.optimise.evaluate import SURFACE_TOLERANCE
from p2p_tamp.optimise.problem import OptimisationProblem, build_problem
from p2p_tamp.perception.scene_map import SceneMap
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import PlanningProblem, load_planning_problem
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.sim.scene import Scene
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact, GroundAction, Skeleton
from tests.conftest import PROBLEMS

PACKING = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"
SMALL = CemConfig(samples=64, iterations=3, elites=8)


@dataclass(frozen=True)
class Setup:
    planner: Planner
    problem: PlanningProblem
    scene: Scene
    scene_map: SceneMap
    detection: Detection

    def optimisation_problem(self, detection: Detection | None = None) -> OptimisationProblem:
        """pick(mug_1, table) → place(mug_1, shelf_low), towards the problem's goal."""
        skeleton = Skeleton(
            (
                GroundAction("pick", ("mug_1", "table")),
                GroundAction("place", ("mug_1", "shelf_low")),
            )
        )
        movable, _ = self.problem.types_of(self.detection.names)
        return build_problem(
            self.detection if detection is None else detection,
            self.problem.bindings.to_primitives(skeleton),
            sorted(self.problem.task.goal().facts),
            self.planner.thresholds,
            movable,
            self.scene_map.centres(),
            # a detection of the test's making is not the map's scene: its clouds are the truth
            self.scene_map.shelf_footprints() if detection is None else {},
        )


@pytest.fixture(scope="module")
def setup() -> Iterator[Setup]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the machine's cores are shared
    planner = Planner(PlannerConfig(), PROBLEMS.parent / "learned_models")
    problem, scene = load_planning_problem(PACKING), load_problem_scene(PACKING)
    with SimRobot(scene) as robot:
        observation = robot.observe()
    detection = planner.detect(problem, observation, seed=0)
    yield Setup(planner, problem, scene, observation.scene_map, detection)
    torch.set_num_threads(threads)


def run_cem(
    setup: Setup, problem: OptimisationProblem, config: CemConfig, seed: int
) -> OptimiseResult:
    generator = torch.Generator().manual_seed(seed)
    return optimise(setup.planner.checkpoint.model, "hybrid", problem, config, generator)


@pytest.mark.sim
def test_cem_solves_a_feasible_placement(setup: Setup) -> None:
    problem = setup.optimisation_problem()
    result = run_cem(setup, problem, SMALL, seed=0)
    assert result.status is OptimiseStatus.SOLVED and result.feasible
    assert result.score >= SMALL.success
    assert result.unscored == ()  # mug_1 and shelf_low are both observed
    (step,) = problem.steps
    x, y = result.params[0, :2]
    assert step.low[0] <= x <= step.high[0] and step.low[1] <= y <= step.high[1]
    assert 1 <= len(result.history) <= SMALL.iterations
    assert result.candidates == SMALL.samples * len(result.history)
    # the predicted final state holds the goal fact (its probability is the score, > ε_s)
    assert Fact("on", ("mug_1", "shelf_low")) in {f.fact for f in result.trajectory[-1].facts}
    assert "mug_1" in result.trajectory[-1].displacements
    # and the placement really works in the simulator
    with World(setup.scene) as world:
        outcome = world.apply("pick_and_place", "mug_1", "shelf_low", (float(x), float(y)))
        assert outcome.stable
        assert Fact("on", ("mug_1", "shelf_low")) in world.pddl_facts()


def _shrunk_shelf(detection: Detection, half_width: float) -> Detection:
    """The detection with shelf_low's cloud squeezed to a (2·half_width)² square at its centre."""
    names = detection.names
    points = detection.scene.points.clone()
    shelf = points[0, names.index("shelf_low")]
    centre = (shelf.amax(0) + shelf.amin(0)) / 2
    spread = (shelf - centre)[:, :2]
    shelf[:, :2] = centre[:2] + spread / spread.abs().amax(0) * half_width
    return replace(detection, scene=replace(detection.scene, points=points))


@pytest.mark.sim
def test_cem_reports_infeasible_when_the_region_is_too_small(setup: Setup) -> None:
    # a 2 cm square of shelf for a mug several centimetres wide: every candidate is off-surface
    problem = setup.optimisation_problem(_shrunk_shelf(setup.detection, 0.01))
    # the premise: the mug's footprint is wider than the region plus the tolerance on each side
    mug = setup.detection.scene.points[0, setup.detection.names.index("mug_1")].numpy()
    allowed = 2 * (0.01 + SURFACE_TOLERANCE)
    assert (mug.max(0)[:2] - mug.min(0)[:2] > allowed).any()
    result = run_cem(setup, problem, SMALL, seed=0)
    assert result.status is OptimiseStatus.INFEASIBLE and not result.feasible
    assert result.history == (0.0,) * SMALL.iterations  # no early stop without a feasible one
    assert result.candidates == SMALL.samples * SMALL.iterations
    # mug_1 is the only movable object: nothing can block it or collide with it
    assert result.rejections == {
        "blocked": (0,),
        "collision": (0,),
        "interpenetration": (0,),
        "off-surface": (result.candidates,),
    }


@pytest.mark.sim
def test_same_seed_same_result(setup: Setup) -> None:
    problem = setup.optimisation_problem()
    config = CemConfig(samples=32, iterations=2, elites=4, stop_early=False)
    first, again = (run_cem(setup, problem, config, seed=3) for _ in range(2))
    np.testing.assert_array_equal(first.params, again.params)
    assert (first.score, first.history, first.rejections) == (
        again.score,
        again.history,
        again.rejections,
    )
    other = run_cem(setup, problem, config, seed=4)
    assert not np.array_equal(first.params, other.params)


@pytest.mark.sim
def test_elites_are_carried_so_the_best_score_never_drops(setup: Setup) -> None:
    config = CemConfig(samples=32, iterations=3, elites=4, stop_early=False)
    result = run_cem(setup, setup.optimisation_problem(), config, seed=1)
    assert len(result.history) == config.iterations  # stop_early=False runs every iteration
    assert all(b >= a - 1e-4 for a, b in zip(result.history, result.history[1:], strict=False))
    assert result.score == pytest.approx(max(result.history), abs=1e-4)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"samples": 0}, "samples: must be at least 1"),
        ({"iterations": 0}, "iterations: must be at least 1"),
        ({"elites": 0}, r"elites: must be in 1..samples \(256\)"),
        ({"samples": 8, "elites": 9}, r"elites: must be in 1..samples \(8\), got 9"),
        ({"success": 0.0}, r"success: must be in \(0, 1\]"),
        ({"success": 1.5}, r"success: must be in \(0, 1\]"),
    ],
)
def test_cem_config_validation(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        CemConfig(**kwargs)  # type: ignore[arg-type]


def test_cem_config_accepts_its_edges() -> None:
    assert CemConfig(samples=1, iterations=1, elites=1, success=1.0).elites == 1
