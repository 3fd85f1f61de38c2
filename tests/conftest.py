"""Shared fixtures: repository paths and the IPC domains that pddlgym ships (written by others)."""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from p2p_tamp.symbolic.bindings import Bindings
    from p2p_tamp.symbolic.pddl import PddlTask
    from p2p_tamp.symbolic.successors import TransitionModel

ROOT = Path(__file__).resolve().parents[1]
#: An absolute path of a machine (/word/...; a URL's "//" is not one), which docs and shipped
#: files must not name.
MACHINE_PATH = re.compile(r"(?<![\w/.:])/(work|tmp|root|home|Users|mnt|data)\b")
KITCHEN = ROOT / "domains" / "kitchen.pddl"
PROBLEMS = ROOT / "problems"


def pddlgym_pddl_dir() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("pddlgym")
    assert spec is not None and spec.origin is not None
    return Path(spec.origin).parent / "pddl"


# Standard IPC domains as pddlgym ships them: (domain file, problem folder or our fixture problem).
# pddlgym's logistics problems have 20 cities, too large for pyperplan in a test; we use our own
# small instance of the unchanged domain.
IPC_DOMAINS = {
    "blocks": ("blocks_operator_actions.pddl", "blocks_operator_actions_test"),
    "gripper": ("gripper.pddl", "gripper_test"),
    "logistics": ("manylogistics.pddl", str(ROOT / "tests/fixtures/pddl/logistics-small.pddl")),
}


@pytest.fixture(params=sorted(IPC_DOMAINS))
def ipc_task_files(request: pytest.FixtureRequest) -> tuple[Path, Path]:
    """(domain, problem) of each IPC domain: its smallest shipped problem, or our fixture."""
    domain_name, problems = IPC_DOMAINS[request.param]
    base = pddlgym_pddl_dir()
    if problems.endswith(".pddl"):
        return base / domain_name, Path(problems)
    files = sorted((base / problems).glob("*.pddl"), key=lambda p: (p.stat().st_size, p.name))
    return base / domain_name, files[0]


@pytest.fixture(scope="module")
def one_torch_thread() -> Iterator[None]:
    """torch on one thread for a module's tests: the machine's cores are shared."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def planner_calls(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The names of the problems the symbolic planner really ran on (not read from a plan
    cache), in order."""
    from p2p_tamp.symbolic import planning

    calls: list[str] = []
    real = planning._solve

    def counted(task, *args):  # type: ignore[no-untyped-def]
        calls.append(task.name)
        return real(task, *args)

    monkeypatch.setattr(planning, "_solve", counted)
    return calls


@functools.cache
def task_and_bindings(problem: Path) -> tuple[PddlTask, Bindings]:
    """A kitchen problem's task and bindings, parsed once per session (tasks are not changed by
    the code under test)."""
    from p2p_tamp.symbolic.bindings import bindings_path_for, load_bindings
    from p2p_tamp.symbolic.pddl import load_task

    task = load_task(KITCHEN, problem)
    return task, load_bindings(bindings_path_for(KITCHEN), task.problem)


Transitions = Callable[[Path], "TransitionModel"]


@pytest.fixture(scope="module")
def transitions_for() -> Iterator[Transitions]:
    """One transition model per problem, built on first use (grounding takes seconds); the
    models are only queried, never changed."""
    from p2p_tamp.symbolic.successors import TransitionModel

    models: dict[Path, TransitionModel] = {}

    def get(problem: Path) -> TransitionModel:
        if problem not in models:
            models[problem] = TransitionModel(task_and_bindings(problem)[0])
        return models[problem]

    yield get
    for model in models.values():
        model.close()
