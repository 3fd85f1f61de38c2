"""Planning from observations, with no simulator inside the planner: the simulator's observation
saved as files plans as the simulator path does, a hand-made observation plans, the planning path
never imports PyBullet, and observation input that does not fit the problem is named."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.evaluation.roundtrip import same_plan
from p2p_tamp.optimise.cem import CemConfig
from p2p_tamp.perception.observation import Observation, load_observation, save_observation
from p2p_tamp.perception.scene_map import MapBox, SceneMap
from p2p_tamp.planner import Planner, PlannerConfig, PlanStatus, load_planning_problem
from p2p_tamp.sim.robot import SimRobot
from tests.conftest import PROBLEMS, ROOT

pytestmark = pytest.mark.usefixtures("one_torch_thread")

SMALL = PlannerConfig(cem=CemConfig(samples=64, iterations=2, elites=8), skeletons=2)
#: One shipped problem of each family.
FAMILIES = (
    "packing/packing-2-0",
    "retrieval/retrieval-2-0",
    "drawer/drawer-1-1",
    "multi-retrieval/multi-retrieval-2-0",
)


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner(SMALL)


@pytest.mark.slow
@pytest.mark.sim
@pytest.mark.parametrize("name", FAMILIES)
def test_saved_observations_plan_as_the_simulator_does(
    planner: Planner, name: str, tmp_path: Path
) -> None:
    """Both forms, clouds (every back-projected pixel of each mask) and raw (depth + labels +
    camera), written to files and read back: the same plan, to 1e-6, as from the simulator."""
    path = PROBLEMS / "test" / f"{name}.pddl"
    problem = load_planning_problem(path)
    with SimRobot(load_problem_scene(path)) as robot:
        direct = planner.plan(problem, robot.observe())
        save_observation(robot.observe_clouds(), tmp_path / "clouds")
        save_observation(robot.observe(), tmp_path / "raw")
    assert direct.status is PlanStatus.SOLVED, direct.message
    for form in ("clouds", "raw"):
        observation = load_observation(tmp_path / form)
        assert observation.form == form
        from_files = planner.plan(problem, observation)
        assert same_plan(from_files, direct), (from_files.plan, direct.plan)
        moved = [replace(s, params=(s.params[0] + 2e-6, *s.params[1:])) for s in from_files.plan]
        assert not same_plan(replace(from_files, plan=tuple(moved)), direct)  # it can tell


HAND_TASK = """(define (problem two-boxes) (:domain kitchen)
  (:objects box_1 box_2 - movable shelf_low table - fixed)
  (:init (hand-empty))
  (:goal (and (on box_1 shelf_low) (on box_2 shelf_low))))
"""
SHELF = MapBox("shelf_low", "shelf", (0.0, 0.0, 0.28), (0.16, 0.30, 0.02))
TABLE = MapBox("table", "table", (0.0, 0.0, -0.025), (3.0, 3.0, 0.05))


def box_cloud(centre: tuple[float, float, float], rng: np.random.Generator) -> np.ndarray:
    """Points on the faces of a 5 × 5 × 6 cm box that a camera in front (−y) and above sees."""
    c, h, n = np.array(centre), np.array([0.025, 0.025, 0.03]), 400
    front = np.c_[rng.uniform(-h[0], h[0], n), np.full(n, -h[1]), rng.uniform(-h[2], h[2], n)]
    top = np.c_[rng.uniform(-h[0], h[0], n), rng.uniform(-h[1], h[1], n), np.full(n, h[2])]
    return np.concatenate([front, top]) + c


def hand_made(tmp_path: Path) -> tuple[Path, Observation]:
    task = tmp_path / "two-boxes.pddl"
    task.write_text(HAND_TASK)
    rng = np.random.default_rng(0)
    clouds = {
        "box_1": box_cloud((-0.06, -0.32, 0.03), rng),
        "box_2": box_cloud((0.07, -0.40, 0.03), rng),
    }
    return task, Observation.from_clouds(clouds, SceneMap((SHELF, TABLE)))


@pytest.mark.slow
def test_a_hand_made_observation_plans(tmp_path: Path) -> None:
    """Two boxes of points and a shelf map, no simulator: the table is the map's (the boxes
    stand on its top), the shelf board's cloud is made from its box."""
    task, observation = hand_made(tmp_path)
    result = Planner(PlannerConfig()).plan(load_planning_problem(task), observation)
    assert result.status is PlanStatus.SOLVED, result.message
    assert sorted((s.primitive, s.object, s.target) for s in result.plan) == [
        ("pick_and_place", "box_1", "shelf_low"),
        ("pick_and_place", "box_2", "shelf_low"),
    ]
    low, high = SHELF.footprint()
    for step in result.plan:
        assert np.all(np.asarray(step.params) >= low) and np.all(np.asarray(step.params) <= high)
    x = [np.asarray(s.params) for s in result.plan]
    assert np.abs(x[0] - x[1]).max() >= 0.05  # the boxes do not overlap
    assert "shelf_low" in result.names and "table" not in result.names


def test_observation_input_that_does_not_fit_the_problem_is_named(
    planner: Planner, tmp_path: Path
) -> None:
    task, observation = hand_made(tmp_path)
    problem = load_planning_problem(task)
    stranger = replace(observation, names=("box_1", "ghost_1"))
    with pytest.raises(ValueError, match=r"names\[1\] is 'ghost_1', not an object of problem"):
        planner.plan(problem, stranger)
    no_shelf = replace(observation, scene_map=SceneMap((TABLE,)))
    with pytest.raises(ValueError, match=r"on\(box_1, shelf_low\) names 'shelf_low', which"):
        planner.plan(problem, no_shelf)
    one = Observation.from_clouds({"box_1": observation.clouds[0]}, observation.scene_map)  # type: ignore[index]
    with pytest.raises(ValueError, match="box_2 of problem two-boxes neither observed nor"):
        planner.plan(problem, one)
    oracle = Planner(replace(SMALL, method="oracle"))
    with pytest.raises(ValueError, match="method oracle reads the true state: pass truth="):
        oracle.plan(problem, observation)


_NO_SIMULATOR = """
import sys
from p2p_tamp.perception.observation import load_observation
from p2p_tamp.planner import Planner, PlannerConfig, load_planning_problem
problem = load_planning_problem(sys.argv[1])
result = Planner(PlannerConfig()).plan(problem, load_observation(sys.argv[2]))
assert result.status.value == "solved", result.message
loaded = sorted(m for m in sys.modules if m == "pybullet" or m.startswith("p2p_tamp.sim"))
print(loaded)
"""


@pytest.mark.slow
@pytest.mark.sim
def test_planning_from_files_never_imports_the_simulator(tmp_path: Path) -> None:
    path = PROBLEMS / "test" / "packing" / "packing-2-0.pddl"
    with SimRobot(load_problem_scene(path)) as robot:
        save_observation(robot.observe(), tmp_path / "obs")
    run = subprocess.run(
        [sys.executable, "-c", _NO_SIMULATOR, str(path), str(tmp_path / "obs")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"


#: Subpackages on the planning path: none of them may import the simulator.
PLANNING_PATH = ("planner", "detect", "perception", "proposers", "rollout", "model", "symbolic")
#: Top-level modules on it.
PLANNING_MODULES = ("convex.py", "registry.py", "translate.py", "vocabulary.py", "shipped")


def test_the_planning_path_imports_nothing_from_sim() -> None:
    """Every import statement, lazy ones in functions included, of the planning path's modules;
    the optimisers' only way in is the oracle's module, which the registry imports when the
    oracle runs."""
    offenders = []
    files = [f for d in PLANNING_PATH for f in (ROOT / "p2p_tamp" / d).rglob("*.py")]
    files += [f for m in PLANNING_MODULES for f in (ROOT / "p2p_tamp").glob(f"{m}/**/*.py")]
    files += [ROOT / "p2p_tamp" / m for m in PLANNING_MODULES if m.endswith(".py")]
    files += [f for f in (ROOT / "p2p_tamp" / "optimise").glob("*.py") if f.name != "oracle.py"]
    for file in files:
        for node in ast.walk(ast.parse(file.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [
                f"{file.relative_to(ROOT)}: {n}"
                for n in names
                if n.startswith("p2p_tamp.sim") or n == "pybullet"
            ]
    assert offenders == []


@pytest.mark.slow
@pytest.mark.sim
def test_p2p_observe_then_plan_from_the_files(tmp_path: Path) -> None:
    path = PROBLEMS / "test" / "packing" / "packing-2-0.pddl"

    def p2p(*args: str) -> dict[str, object]:
        run = subprocess.run(
            [sys.executable, "-m", "p2p_tamp", *args, "--json"],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            timeout=300,
        )
        assert run.returncode == 0, run.stderr
        return dict(json.loads(run.stdout))

    wrote = p2p("observe", str(path), "--out", "obs", "--raw")
    assert wrote["form"] == "raw" and "shelf_low" in wrote["boxes"]  # type: ignore[operator]
    planned = p2p("plan", str(path), "--observation", "obs", "--samples", "64", "--out", "run")
    assert planned["status"] == "solved" and planned["execution"] is None
    assert (tmp_path / "run" / "plan.png").stat().st_size > 10_000
