"""Points2Plans as a unified-planning engine: through `OneshotPlanner` on problems PDDLReader read,
plans the validator accepts and that are `p2p plan --observation`'s with the same settings and
seed, and the statuses of the other paths."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.exceptions import UPUsageError
from unified_planning.io import PDDLReader
from unified_planning.model import Fluent, InstantaneousAction, Problem
from unified_planning.shortcuts import IntType, OneshotPlanner, PlanValidator

import p2p_tamp.up
from p2p_tamp.cli import main
from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.perception.observation import Observation, save_observation
from p2p_tamp.planner.records import PlanResult
from p2p_tamp.sim.robot import SimRobot
from tests.conftest import KITCHEN, PROBLEMS

pytestmark = pytest.mark.usefixtures("one_torch_thread")

FAMILIES = ("packing", "retrieval", "drawer", "multi-retrieval")
SMALL = {"samples": 64, "iterations": 2, "skeletons": 2}


def first_problems(family: str, count: int = 5) -> list[Path]:
    return sorted((PROBLEMS / "test" / family).glob("*.pddl"))[:count]


def observed(path: Path) -> Observation:
    with SimRobot(load_problem_scene(path)) as robot:
        return robot.observe()


def cli_plan(path: Path, folder: Path, capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    """`p2p plan PATH --observation FOLDER --json` with the engine's settings, in this process."""
    capsys.readouterr()
    args = ["--samples", "64", "--iterations", "2", "--skeletons", "2", "--seed", "0"]
    code = main(["plan", str(path), "--observation", str(folder), "--json", *args])
    plan: dict[str, Any] = json.loads(capsys.readouterr().out)["plan"]
    assert code == (0 if plan["status"] == "solved" else 1)
    return plan


def same_steps(printed: dict[str, Any], ours: PlanResult) -> bool:
    """The printed plan (parameters rounded to 1e-6) is `ours`: status, steps, score, facts."""
    steps = [(s["primitive"], s["object"], s["target"]) for s in printed["plan"]]
    return (
        printed["status"] == ours.status.value
        and steps == [(s.primitive, s.object, s.target) for s in ours.plan]
        and all(
            np.allclose(s["params"], t.params, atol=2e-6)
            for s, t in zip(printed["plan"], ours.plan, strict=True)
        )
        and abs(printed["score"] - ours.score) <= 2e-6
        and printed["detected"] == ours.to_dict()["detected"]
    )


@pytest.mark.slow
@pytest.mark.sim
@pytest.mark.parametrize("family", FAMILIES)
def test_the_engine_plans_as_the_command_line_and_the_validator_accepts(
    family: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    reader = PDDLReader()
    solved = 0
    for path in first_problems(family):
        folder = tmp_path / path.stem
        save_observation(observed(path), folder)
        problem = reader.parse_problem(str(KITCHEN), str(path))
        params = {"observation": folder, "domain": KITCHEN, **SMALL}
        with OneshotPlanner(name="points2plans", params=params) as engine:
            result = engine.solve(problem)
        assert isinstance(result, p2p_tamp.up.Points2PlansResult)
        ours = result.planned
        assert ours is not None and same_steps(cli_plan(path, folder, capsys), ours), path.stem
        complete = ours.status.value == "solved" and ours.complete
        assert (result.status is Status.SOLVED_SATISFICING) == complete, path.stem
        if not complete:  # no plan, or one up to an `open` that must show a hidden object
            assert result.plan is None and result.log_messages, path.stem
            if ours.status.value == "solved":
                assert result.status is Status.UNSOLVABLE_INCOMPLETELY
                assert "a new observation is needed" in result.log_messages[0].message
            continue
        solved += 1
        with PlanValidator(problem_kind=problem.kind) as validator:
            assert validator.validate(problem, result.plan).status.name == "VALID", path.stem
        carried = [result.plan.actions[s.action].action.name for s in result.steps]
        assert len(result.steps) == len(ours.plan)
        for step, planned in zip(result.steps, ours.plan, strict=True):
            assert (step.primitive, step.object, step.target) == (
                planned.primitive,
                planned.object,
                planned.target,
            )
            np.testing.assert_allclose([p.value for p in step.parameters], planned.params)
            assert all(p.frame == "world" and p.unit == "m" for p in step.parameters)
        assert set(carried) <= {"place", "toss", "open", "close"}
    assert solved >= 2


def test_unknown_params_are_named_with_the_known_ones() -> None:
    with pytest.raises(UPUsageError, match=r"unknown params nope; known: observation, map"):
        OneshotPlanner(name="points2plans", params={"observation": "obs", "nope": 1})
    with pytest.raises(UPUsageError, match="params need an observation"):
        OneshotPlanner(name="points2plans", params={})
    # the planner's settings are checked when the engine is made, before any work
    params = {"observation": "obs", "constraints": "magic"}
    with pytest.raises(UPUsageError, match="constraints: unknown 'magic'; known: geometric"):
        OneshotPlanner(name="points2plans", params=params)
    with pytest.raises(UPUsageError, match=r"clearance: must be ≥ 0 m, got -0\.1"):
        OneshotPlanner(name="points2plans", params={"observation": "obs", "clearance": -0.1})


def test_a_numeric_problem_is_unsupported_before_any_work() -> None:
    problem = Problem("counter")
    count = Fluent("count", IntType())
    problem.add_fluent(count, default_initial_value=0)
    step = InstantaneousAction("step")
    step.add_increase_effect(count, 1)
    problem.add_action(step)
    problem.add_goal(count() >= 2)
    params = {"observation": "never-read"}  # no file is opened
    with OneshotPlanner(name="points2plans", params=params) as engine:
        assert not engine.supports(problem.kind)
        with pytest.warns(UserWarning, match="cannot establish whether points2plans"):
            result = engine.solve(problem)
    assert result.status is Status.UNSUPPORTED_PROBLEM and result.plan is None
    assert "INT_FLUENTS" in result.log_messages[0].message


@pytest.mark.sim
def test_a_timeout_is_a_timeout(tmp_path: Path) -> None:
    path = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"
    save_observation(observed(path), tmp_path)
    problem = PDDLReader().parse_problem(str(KITCHEN), str(path))
    params = {"observation": tmp_path, "domain": KITCHEN, **SMALL}
    with OneshotPlanner(name="points2plans", params=params) as engine:
        result = engine.solve(problem, timeout=1e-6)
    assert result.status is Status.TIMEOUT and result.plan is None
    assert "timed out" in result.log_messages[0].message


@pytest.mark.slow
@pytest.mark.sim
def test_the_readme_engine_example_runs(tmp_path: Path) -> None:
    import subprocess
    import sys

    from tests.test_docs import readme_block

    path = PROBLEMS / "test" / "packing" / "packing-2-0.pddl"
    save_observation(observed(path), tmp_path / "obs")
    (tmp_path / "task.pddl").write_text(path.read_text())
    code = readme_block("With unified-planning (`tests/test_up_engine.py` runs this block):")
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300
    )
    assert run.returncode == 0, run.stderr
    assert "VALID" in run.stdout and "pick_and_place" in run.stdout
