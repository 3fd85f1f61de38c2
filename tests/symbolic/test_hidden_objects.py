"""The kitchen domain's `hidden` predicate: an object no cloud shows cannot be picked until opening
its drawer (further) reveals it; the transition model takes the compiled variant of `open` whose
conditional effects apply; and the planner's hidden-object prior."""

from __future__ import annotations

from collections.abc import Iterable
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.detect.state import hidden_object_facts
from p2p_tamp.planner.problem import PlanningProblem, load_planning_problem
from p2p_tamp.symbolic.pddl import PddlTask, load_task
from p2p_tamp.symbolic.planning import solve
from p2p_tamp.symbolic.records import Fact, GroundAction, PlanStatus, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel
from tests.conftest import KITCHEN, PROBLEMS
from tests.symbolic.test_successors import _random_walk_agrees

# mesh_1 and box_1 in the closed drawer_1; goal: mesh_1 on the table, the drawer closed.
DRAWER = PROBLEMS / "test" / "drawer" / "drawer-2-10.pddl"
OPEN = GroundAction("open", ("drawer_1",))
STATIC = (Fact("hand-empty"), Fact("container", ("bin_1",)), Fact("container", ("drawer_1",)))


@cache
def drawer_task() -> PddlTask:
    return load_task(KITCHEN, DRAWER)


def state(*texts: str) -> SymbolicState:
    return SymbolicState(frozenset(STATIC) | {Fact.parse(t) for t in texts})


def task_from(state: SymbolicState, folder: Path) -> PddlTask:
    return drawer_task().with_initial_state(state)


#: The drawer opened a little: box_1 seen in it, mesh_1 hidden at its back.
OPENED_HIDDEN = state(
    "(opened drawer_1)", "(inside box_1 drawer_1)", "(inside mesh_1 drawer_1)", "(hidden mesh_1)"
)


def test_the_detected_state_is_the_tasks_initial_state(tmp_path: Path) -> None:
    task = task_from(OPENED_HIDDEN, tmp_path)
    assert task.initial_state() == OPENED_HIDDEN
    assert task.goal() == drawer_task().goal()
    with TransitionModel(task) as model:
        assert model.initial_state() == OPENED_HIDDEN


def test_a_hidden_object_cannot_be_picked_and_open_reveals_it(tmp_path: Path) -> None:
    with TransitionModel(task_from(OPENED_HIDDEN, tmp_path)) as model:
        applicable = model.applicable(OPENED_HIDDEN)
        assert GroundAction("pick", ("mesh_1", "drawer_1")) not in applicable
        assert GroundAction("pick", ("box_1", "drawer_1")) in applicable  # seen: pickable
        assert OPEN in applicable  # opened already, but something is hidden in it
        after = model.successor(OPENED_HIDDEN, OPEN)
        assert after.facts == OPENED_HIDDEN.facts - {Fact("hidden", ("mesh_1",))}
        assert GroundAction("pick", ("mesh_1", "drawer_1")) in model.applicable(after)
        assert OPEN not in model.applicable(after)  # nothing left to reveal


def test_opening_a_closed_drawer_reveals_everything_in_it(tmp_path: Path) -> None:
    closed = state(
        "(closed drawer_1)",
        "(inside box_1 drawer_1)",
        "(inside mesh_1 drawer_1)",
        "(hidden mesh_1)",
        "(hidden box_1)",
    )
    with TransitionModel(task_from(closed, tmp_path)) as model:
        assert not any(a.name == "pick" for a in model.applicable(closed))
        after = model.successor(closed, OPEN)
    assert after == state(
        "(opened drawer_1)", "(inside box_1 drawer_1)", "(inside mesh_1 drawer_1)"
    )


def test_open_reveals_only_what_is_in_the_drawer(tmp_path: Path) -> None:
    # box_1 is hidden but on the table (not in the drawer): the opened drawer has nothing to show.
    elsewhere = state(
        "(opened drawer_1)", "(inside mesh_1 drawer_1)", "(on box_1 table)", "(hidden box_1)"
    )
    with TransitionModel(task_from(elsewhere, tmp_path)) as model:
        applicable = model.applicable(elsewhere)
    assert OPEN not in applicable
    assert GroundAction("pick", ("box_1", "table")) not in applicable
    assert GroundAction("pick", ("mesh_1", "drawer_1")) in applicable


def test_without_hidden_facts_an_opened_drawer_cannot_be_opened(tmp_path: Path) -> None:
    opened = state("(opened drawer_1)", "(inside box_1 drawer_1)", "(inside mesh_1 drawer_1)")
    with TransitionModel(task_from(opened, tmp_path)) as model:
        applicable = model.applicable(opened)
        assert OPEN not in applicable
        assert GroundAction("close", ("drawer_1",)) in applicable
        with pytest.raises(ValueError, match=r"open\(drawer_1\) is not applicable"):
            model.successor(opened, OPEN)


def test_transition_model_agrees_with_unified_planning_from_a_hidden_state(
    tmp_path: Path,
) -> None:
    task = task_from(OPENED_HIDDEN, tmp_path)
    assert sum(_random_walk_agrees(task, seed, steps=6) for seed in range(2)) >= 4


def test_fast_downward_opens_the_drawer_first(tmp_path: Path) -> None:
    result = solve(task_from(OPENED_HIDDEN, tmp_path), "fast-downward", 30)
    assert result.status is PlanStatus.SOLVED and result.valid, result.message
    assert result.skeleton is not None
    assert result.skeleton.actions == (
        OPEN,
        GroundAction("pick", ("mesh_1", "drawer_1")),
        GroundAction("place", ("mesh_1", "table")),
        GroundAction("close", ("drawer_1",)),
    )


# ----------------------------------------------------------------------------- the prior
@cache
def drawer_problem() -> PlanningProblem:
    return load_planning_problem(DRAWER)


NAMES = ("mesh_1", "box_1", "drawer_1", "table")


def hidden_facts(present: Iterable[bool], *facts: str) -> set[Fact]:
    objects = drawer_problem().task.objects()
    return hidden_object_facts(
        NAMES, np.array(list(present)), objects, {Fact.parse(f) for f in facts}
    )


@pytest.mark.parametrize("drawer", ["(opened drawer_1)", "(closed drawer_1)"])
def test_an_unseen_movable_is_hidden_in_the_one_detected_drawer(drawer: str) -> None:
    got = hidden_facts([False, True, True, True], drawer, "(inside box_1 drawer_1)")
    assert got == {Fact("inside", ("mesh_1", "drawer_1")), Fact("hidden", ("mesh_1",))}


def test_every_unseen_movable_is_hidden() -> None:
    got = hidden_facts([False, False, True, True], "(closed drawer_1)")
    assert got == {
        Fact("inside", ("mesh_1", "drawer_1")),
        Fact("hidden", ("mesh_1",)),
        Fact("inside", ("box_1", "drawer_1")),
        Fact("hidden", ("box_1",)),
    }


def test_no_hidden_facts_when_everything_is_seen_or_no_drawer_is_detected() -> None:
    assert hidden_facts([True, True, True, True], "(opened drawer_1)") == set()
    assert hidden_facts([False, True, False, True], "(on box_1 table)") == set()
    assert hidden_facts([False, True, True, True]) == set()
