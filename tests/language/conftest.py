"""The language tests' fixtures: a loopback endpoint per test, transition models per module."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from p2p_tamp.symbolic.bindings import Bindings, bindings_path_for, load_bindings
from p2p_tamp.symbolic.pddl import PddlTask, load_task
from p2p_tamp.symbolic.successors import TransitionModel
from tests.conftest import KITCHEN
from tests.language.loopback import Loopback


@functools.cache
def task_and_bindings(problem: Path) -> tuple[PddlTask, Bindings]:
    task = load_task(KITCHEN, problem)
    return task, load_bindings(bindings_path_for(KITCHEN), task.problem)


Transitions = Callable[[Path], TransitionModel]


@pytest.fixture(scope="module")
def transitions_for() -> Iterator[Transitions]:
    """One transition model per problem (grounding takes seconds), only ever queried."""
    models: dict[Path, TransitionModel] = {}

    def get(problem: Path) -> TransitionModel:
        if problem not in models:
            models[problem] = TransitionModel(task_and_bindings(problem)[0])
        return models[problem]

    yield get
    for model in models.values():
        model.close()


@pytest.fixture
def server() -> Iterator[Loopback]:
    with Loopback() as running:
        yield running
