"""PddlTask.with_goal and PlanningProblem.with_goal: another goal in memory, checked against the
problem's predicates, objects and types, with errors that name the fact."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from p2p_tamp.planner.problem import PlanningProblem, load_planning_problem
from p2p_tamp.symbolic.pddl import PddlTask, load_task
from p2p_tamp.symbolic.planning import solve
from p2p_tamp.symbolic.records import Fact, Goal, GroundAction, PlanStatus, SymbolicState
from tests.conftest import KITCHEN, PROBLEMS

# mug_1, cylinder_1, cylinder_2, cup_1 on the table; goal: all four on shelf_low.
PACKING = PROBLEMS / "test" / "packing" / "packing-4-0.pddl"
# cylinder_1 shut in the closed drawer_1; goal: it on the table, the drawer closed.
DRAWER = PROBLEMS / "test" / "drawer" / "drawer-1-1.pddl"


@cache
def task(path: str = str(PACKING)) -> PddlTask:
    return load_task(KITCHEN, path)


def goal(*texts: str) -> Goal:
    return Goal.of(Fact.parse(t) for t in texts)


def test_with_goal_replaces_the_goal_and_leaves_the_original() -> None:
    original = task()
    before = original.goal()
    assert before == goal(
        *(f"(on {n} shelf_low)" for n in ("mug_1", "cylinder_1", "cylinder_2", "cup_1"))
    )
    wanted = goal("(on cup_1 shelf_high)", "(inside mug_1 bin_1)")
    changed = original.with_goal(wanted)
    assert changed.goal() == wanted
    assert original.goal() == before  # a copy: the original problem is not touched
    assert changed is not original and changed.problem is not original.problem
    # the rest of the task is the same: name, paths, objects, initial state
    assert changed.name == original.name
    assert changed.problem_path == original.problem_path == PACKING
    assert changed.domain_path == original.domain_path
    assert changed.objects() == original.objects()
    assert changed.initial_state() == original.initial_state()


def test_with_goal_can_be_applied_again_and_accepts_subtypes() -> None:
    # drawer_1 is a drawer where `opened` takes an object; bin_1 a bin where `inside` takes one.
    first = task(str(DRAWER)).with_goal(goal("(opened drawer_1)"))
    second = first.with_goal(goal("(inside cylinder_1 bin_1)", "(hand-empty)"))
    assert first.goal() == goal("(opened drawer_1)")
    assert second.goal() == goal("(inside cylinder_1 bin_1)", "(hand-empty)")


def test_planners_plan_for_the_new_goal() -> None:
    changed = task().with_goal(goal("(on cup_1 shelf_high)"))
    result = solve(changed, "fast-downward", 30)
    assert result.status is PlanStatus.SOLVED and result.valid, result.message
    assert result.skeleton is not None
    assert result.skeleton.actions == (
        GroundAction("pick", ("cup_1", "table")),
        GroundAction("place", ("cup_1", "shelf_high")),
    )


@pytest.mark.parametrize(
    ("facts", "message"),
    [
        (
            ("(flying cup_1)",),
            r"^goal flying\(cup_1\): unknown predicate; known: on, inside, blocking, opened, "
            r"closed, container, holding, hidden, hand-empty$",
        ),
        (("(on cup_9 table)",), r"^goal on\(cup_9, table\): unknown object 'cup_9'$"),
        (("(on cup_1)",), r"^goal on\(cup_1\): on takes 2 arguments$"),
        (("(hand-empty cup_1)",), r"^goal hand-empty\(cup_1\): hand-empty takes 0 arguments$"),
        (("(on table cup_1)",), r"^goal on\(table, cup_1\): table is not a movable$"),
        (("(blocking cup_1 shelf_low)",), r"shelf_low is not a movable$"),
        (("(holding bin_1)",), r"^goal holding\(bin_1\): bin_1 is not a movable$"),
        # the faulty fact is named, whatever comes with it
        (("(on cup_1 shelf_high)", "(on mug_1 drawer_9)"), r"^goal on\(mug_1, drawer_9\): "),
    ],
)
def test_with_goal_errors_name_the_fact(facts: tuple[str, ...], message: str) -> None:
    original = task()
    before = original.goal()
    with pytest.raises(ValueError, match=message):
        original.with_goal(goal(*facts))
    assert original.goal() == before


def test_with_goal_refuses_an_empty_goal() -> None:
    with pytest.raises(ValueError, match=r"^the goal has no facts$"):
        task().with_goal(Goal.of([]))


@cache
def problem() -> PlanningProblem:
    return load_planning_problem(PACKING)


def test_planning_problem_with_goal() -> None:
    original = problem()
    wanted = goal("(on mug_1 shelf_high)")
    changed = original.with_goal(wanted)
    assert isinstance(changed, PlanningProblem) and changed is not original
    assert changed.task.goal() == wanted
    assert original.task.goal() == task().goal()
    # the rest of the problem is kept: bindings, name, static facts
    assert changed.bindings is original.bindings
    assert changed.name == original.name == "packing-4-0"
    assert changed.static_facts() == original.static_facts()
    with pytest.raises(
        ValueError, match=r"goal on\(shelf_low, mug_1\): shelf_low is not a movable"
    ):
        original.with_goal(goal("(on shelf_low mug_1)"))


@pytest.mark.parametrize(
    "problem",
    [
        "packing/packing-4-0",
        "retrieval/retrieval-3-0",
        "drawer/drawer-3-0",
        "multi-retrieval/multi-retrieval-4-0",
    ],
)
def test_with_initial_state_is_what_parsing_the_written_problem_gives(
    problem: str, tmp_path: Path
) -> None:
    """The detected task is the original's model with a new :init (not parsed again): the same
    problem, and the same PDDL for the planners, as parsing the file written for it."""
    from unified_planning.io import PDDLWriter

    task = load_planning_problem(PROBLEMS / "test" / f"{problem}.pddl").task
    facts = sorted(task.initial_state().facts)
    movable = sorted(o for o, kind in task.objects().items() if kind == "movable")
    # Drop a fact, put one object on another, keep the rest.
    state = SymbolicState(frozenset({*facts[1:], Fact("on", (movable[0], movable[-1]))}))
    detected = task.with_initial_state(state)
    written = tmp_path / "detected.pddl"
    written.write_text(detected.to_pddl("init: detected"))
    parsed = load_task(task.domain_path, written)
    assert detected.initial_state() == parsed.initial_state() == state
    assert detected.problem == parsed.problem
    assert PDDLWriter(detected.problem).get_problem() == PDDLWriter(parsed.problem).get_problem()
    assert task.initial_state().facts == frozenset(facts), "the original is unchanged"
    with pytest.raises(ValueError, match="init on\\(nothing, table\\): unknown object"):
        task.with_initial_state(SymbolicState(frozenset({Fact("on", ("nothing", "table"))})))
