"""Input errors raised in worker processes (sweep, evaluate) reach the parent whole: the
default exception pickling calls ``cls(str(error))``, which fails for an error whose
constructor takes more than the message, and a failed unpickle breaks the whole pool."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from p2p_tamp.language.goals import GoalTextError
from p2p_tamp.symbolic.bindings import BindingsError
from p2p_tamp.symbolic.pddl import PddlError


@pytest.mark.parametrize(
    "error",
    [
        PddlError(Path("problems/x.pddl"), "unknown  object\n ghost_1", 12),
        PddlError("problems/x.pddl", "no domain"),
        BindingsError(Path("domains/kitchen.bindings.json"), "pick: unknown key 'lo'", 3),
        GoalTextError("no object is called 'the red mug'", "the red mug", ["mug_1", "mug_2"]),
    ],
    ids=["pddl-line", "pddl", "bindings", "goal-text"],
)
def test_error_survives_pickling_with_its_fields(error: Exception) -> None:
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is type(error)
    assert str(copy) == str(error)
    assert vars(copy) == vars(error)
