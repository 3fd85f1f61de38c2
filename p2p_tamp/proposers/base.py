"""The task-plan proposer protocol and its registry.

A proposer turns a symbolic problem (the domain, the *detected* initial state, the goal) into
skeletons, lazily and best first; the planner pulls from it until the optimiser accepts one.
Subclasses implement `_propose`; `propose` does the checks every proposer shares: each skeleton
is precondition-valid from the detected state, its pick/place pairs bind to primitives, it is
within the depth, and no skeleton is yielded twice.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import ClassVar, Final

from p2p_tamp.symbolic.bindings import Bindings
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.records import Skeleton
from p2p_tamp.symbolic.successors import TransitionModel


@dataclass(frozen=True)
class ProposerConfig:
    """Options every proposer understands. depth: most PDDL actions in a skeleton (a
    pick-and-place is two); timeout: seconds for one call of an external planner."""

    depth: int = 12
    timeout: float = 30.0
    planner: str = "fast-downward"

    def __post_init__(self) -> None:
        if self.depth < 1:
            raise ValueError(f"depth: must be at least 1, got {self.depth}")
        if self.timeout <= 0:
            raise ValueError(f"timeout: must be positive, got {self.timeout}")


class ProposerError(RuntimeError):
    """A proposer failed (not: found no skeleton), e.g. its planner crashed; the message says
    how. The planner moves on to the next proposer."""


@dataclass(frozen=True)
class Proposal:
    """One skeleton and where it came from (`note`: e.g. "planner", "reordered", "depth 4");
    `reaches_goal`: its symbolic effects reach the goal from the detected state (set by
    `Proposer.propose`)."""

    skeleton: Skeleton
    proposer: str
    note: str = ""
    reaches_goal: bool = False


class Proposer(abc.ABC):
    """Yields skeletons for a task whose initial state is the detected one."""

    name: ClassVar[str]

    def __init__(self, config: ProposerConfig) -> None:
        self.config = config

    def propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        """Distinct, precondition-valid, bindable skeletons within the depth, best first."""
        seen: set[Skeleton] = set()
        for proposal in self._propose(task, bindings, transitions):
            skeleton = proposal.skeleton
            if skeleton in seen or len(skeleton) > self.config.depth:
                continue
            seen.add(skeleton)
            try:
                bindings.to_primitives(skeleton)
                state = transitions.initial_state()
                for action in skeleton.actions:
                    state = transitions.successor(state, action)
            except ValueError:
                continue  # an invalid candidate is never optimised
            yield replace(proposal, reaches_goal=task.goal().satisfied_by(state))

    @abc.abstractmethod
    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]: ...


_PROPOSERS: dict[str, type[Proposer]] = {}


def register_proposer(name: str) -> Callable[[type[Proposer]], type[Proposer]]:
    """Class decorator: make a proposer reachable by name (`p2p plan --proposer NAME`)."""

    def wrap(cls: type[Proposer]) -> type[Proposer]:
        if name in _PROPOSERS:
            raise ValueError(f"proposer {name!r} is already registered")
        cls.name = name
        _PROPOSERS[name] = cls
        return cls

    return wrap


def proposer_names() -> tuple[str, ...]:
    return tuple(_PROPOSERS)


#: The planner's fallback order (paper: the task planner, then search).
FALLBACK: Final = ("pddl", "enumerate")


def fallback_chain(first: str) -> tuple[str, ...]:
    """`first`, then the proposers after it in FALLBACK (an LLM proposer falls back to all)."""
    rest = FALLBACK[FALLBACK.index(first) + 1 :] if first in FALLBACK else FALLBACK
    return (first, *rest)


def build_proposer(name: str, config: ProposerConfig) -> Proposer:
    cls = _PROPOSERS.get(name)
    if cls is None:
        raise ValueError(f"unknown proposer {name!r}; known: {', '.join(_PROPOSERS)}")
    return cls(config)
