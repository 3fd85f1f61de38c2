import os
import subprocess
import time
from pathlib import Path

import pytest

from p2p_tamp.symbolic.pddl import load_task
from p2p_tamp.symbolic.planning import PLANNERS, PlanCache, solve, validate
from p2p_tamp.symbolic.records import GroundAction, PlanStatus, Skeleton
from tests.conftest import KITCHEN, PROBLEMS

ALL_TEST_PROBLEMS = sorted((PROBLEMS / "test").glob("*/*.pddl"))
# The default run samples problem 0 of every family and size; the audit of the whole catalogue
# (when it is regenerated) is `P2P_AUDIT=1 python3 -m pytest tests/symbolic/test_planning.py`.
TEST_PROBLEMS = (
    ALL_TEST_PROBLEMS
    if os.environ.get("P2P_AUDIT")
    else [p for p in ALL_TEST_PROBLEMS if p.stem.endswith("-0")]
)


@pytest.mark.slow
@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("path", TEST_PROBLEMS, ids=lambda p: p.stem)
def test_every_test_problem_is_solved_and_validates(path: Path, planner: str) -> None:
    task = load_task(KITCHEN, path)
    result = solve(task, planner, timeout=60)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.valid is True
    assert result.skeleton is not None and len(result.skeleton) >= 2


def test_the_search_configuration_plans_as_lama_first_does() -> None:
    """Over-approximating negated axioms in the heuristics (FAST_DOWNWARD_SEARCH) changes their
    set-up cost, not the plan: on the 6-object problems, where lama-first's set-up grows with
    (n + 3)^(n - 1), both configurations return the same valid plan."""
    for family in ("packing", "multi-retrieval"):
        task = load_task(KITCHEN, PROBLEMS / "test" / family / f"{family}-6-0.pddl")
        ours, lama = solve(task), solve(task, params={})
        assert ours.status is PlanStatus.SOLVED and ours.valid, ours.message
        assert ours.skeleton == lama.skeleton


def test_ipc_domains_of_others_are_solved(ipc_task_files: tuple[Path, Path]) -> None:
    task = load_task(*ipc_task_files)
    for planner in PLANNERS:
        result = solve(task, planner, timeout=60)
        assert result.status is PlanStatus.SOLVED and result.valid, (planner, result.message)


def test_validator_rejects_a_wrong_plan() -> None:
    task = load_task(KITCHEN, PROBLEMS / "test" / "retrieval" / "retrieval-2-0.pddl")
    blocking = {f.args for f in task.initial_state().facts if f.predicate == "blocking"}
    assert blocking == {("box_1", "cylinder_1")}
    # cylinder_1 is blocked by box_1: picking it first violates a precondition.
    bad = Skeleton(
        (
            GroundAction("pick", ("cylinder_1", "shelf_low")),
            GroundAction("place", ("cylinder_1", "table")),
        )
    )
    valid, reason = validate(task, bad)
    assert not valid and reason
    good = Skeleton(
        (
            GroundAction("pick", ("box_1", "shelf_low")),
            GroundAction("place", ("box_1", "table")),
            GroundAction("pick", ("cylinder_1", "shelf_low")),
            GroundAction("place", ("cylinder_1", "table")),
        )
    )
    assert validate(task, good) == (True, "")


UNSOLVABLE = """(define (problem stuck) (:domain kitchen)
  (:objects cup_1 box_1 - movable shelf_low table - fixed)
  (:init (hand-empty) (on cup_1 shelf_low) (on box_1 shelf_low)
         (blocking box_1 cup_1) (blocking cup_1 box_1))
  (:goal (and (on cup_1 table))))
"""


@pytest.mark.parametrize("planner", PLANNERS)
def test_unsolvable_problem_is_infeasible(tmp_path: Path, planner: str) -> None:
    path = tmp_path / "stuck.pddl"
    path.write_text(UNSOLVABLE)  # each object blocks the other: nothing can be picked
    result = solve(load_task(KITCHEN, path), planner, timeout=60)
    assert result.status is PlanStatus.INFEASIBLE
    assert result.skeleton is None


def _planner_processes() -> list[str]:
    out = subprocess.run(["ps", "-eo", "pid,ppid,args"], capture_output=True, text=True).stdout
    me = str(os.getpid())
    return [line for line in out.splitlines() if "downward" in line and me not in line.split()[:1]]


def test_timeout_is_respected_and_leaves_no_planner_running() -> None:
    task = load_task(KITCHEN, PROBLEMS / "test" / "packing" / "packing-6-0.pddl")
    before = _planner_processes()
    start = time.perf_counter()
    # Fast Downward needs ~0.15 s just to start, so 0.05 s always expires mid-run.
    result = solve(task, "fast-downward", timeout=0.05)
    elapsed = time.perf_counter() - start
    assert result.status is PlanStatus.TIMEOUT
    assert elapsed < 2.0
    time.sleep(0.2)
    # New ones only: planners of other jobs on the machine may start and end meanwhile.
    assert set(_planner_processes()) - set(before) == set()


def test_bad_arguments() -> None:
    task = load_task(KITCHEN, TEST_PROBLEMS[0])
    with pytest.raises(ValueError, match="unknown planner"):
        solve(task, "lama", timeout=1)
    with pytest.raises(ValueError, match="positive"):
        solve(task, "pyperplan", timeout=0)


def test_the_plan_cache_returns_the_planners_outcome_without_planning_again(
    tmp_path: Path, planner_calls: list[str]
) -> None:
    calls = planner_calls
    cache = PlanCache(tmp_path / "cache")
    retrieval = load_task(KITCHEN, PROBLEMS / "test" / "retrieval" / "retrieval-2-0.pddl")
    first = solve(retrieval, cache=cache)
    again = solve(load_task(KITCHEN, retrieval.problem_path), cache=cache)  # parsed anew
    assert calls == ["retrieval-2-0"]
    assert again.status is first.status is PlanStatus.SOLVED
    assert again.skeleton == first.skeleton and again.valid is first.valid is True
    assert again.seconds < first.seconds
    solve(retrieval.with_goal(retrieval.goal()), cache=cache)  # a copy, the same goal: a hit
    assert retrieval.problem.initial_values  # reading it writes the defaults into the explicit
    solve(retrieval, cache=cache)  # values; still the same call
    # Another problem, another planner or other parameters are other calls.
    packing = load_task(KITCHEN, PROBLEMS / "test" / "packing" / "packing-1-0.pddl")
    solve(packing, cache=cache)
    solve(retrieval, "pyperplan", cache=cache)
    solve(retrieval, params={}, cache=cache)
    assert calls == ["retrieval-2-0", "packing-1-0", "retrieval-2-0", "retrieval-2-0"]
    assert len(list(cache.folder.glob("*.json"))) == 4


def test_the_plan_cache_keeps_unsolvable_outcomes_but_not_timeouts(
    tmp_path: Path, planner_calls: list[str]
) -> None:
    calls = planner_calls
    cache = PlanCache(tmp_path / "cache")
    path = tmp_path / "stuck.pddl"
    path.write_text(UNSOLVABLE)
    stuck = load_task(KITCHEN, path)
    assert solve(stuck, cache=cache).status is PlanStatus.INFEASIBLE
    assert solve(stuck, cache=cache).status is PlanStatus.INFEASIBLE
    packing = load_task(KITCHEN, PROBLEMS / "test" / "packing" / "packing-6-0.pddl")
    assert solve(packing, timeout=0.05, cache=cache).status is PlanStatus.TIMEOUT
    assert len(calls) == 2 and len(list(cache.folder.glob("*.json"))) == 1
    # An entry that cannot be read is planned again (and rewritten).
    (entry,) = cache.folder.glob("*.json")
    entry.write_text("{")
    assert solve(stuck, cache=cache).status is PlanStatus.INFEASIBLE
    assert len(calls) == 3 and entry.read_text().startswith('{"status"')
