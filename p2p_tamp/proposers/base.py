"""The task-plan proposer protocol and its registry.

A proposer turns a symbolic problem (the domain, the *detected* initial state, the goal) into
skeletons, lazily and best first; the planner pulls from it until the optimiser accepts one.
Subclasses implement `_propose`; `propose` does the checks every proposer shares: each skeleton
is precondition-valid from the detected state, its pick/place pairs bind to primitives, it is
within the depth, and no skeleton is yielded twice.
"""

from __future__ import annotations

import abc
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar, Final

from p2p_tamp.registry import Registry
from p2p_tamp.symbolic.bindings import Bindings
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.records import Goal, Skeleton, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel

if TYPE_CHECKING:
    from p2p_tamp.language.endpoint import LlmSettings


@dataclass(frozen=True)
class ProposerConfig:
    """Options of the proposers. depth: most PDDL actions in a skeleton (a pick-and-place is
    two); timeout: seconds for one call of an external planner; instruction: the user's words,
    for proposers that read language (empty: they phrase the task's goal themselves); llm: the
    endpoint of the llm proposer; plan_cache: a folder where the pddl proposer keeps its
    planner's outcomes and reads them back for the same call (`symbolic.planning.PlanCache`;
    None plans every time); deadline: the `time.monotonic()` by which the proposer must be
    done, its share of the planning timeout (set by the planner; None: no limit), which its
    planner calls and the llm's calls and retries keep within."""

    depth: int = 12
    timeout: float = 30.0
    planner: str = "fast-downward"
    instruction: str = ""
    llm: LlmSettings | None = None
    plan_cache: Path | None = None
    deadline: float | None = None

    def left(self, limit: float) -> float:
        """Seconds the next call may take: `limit`, or less when the deadline is nearer;
        ProposerError when it has passed."""
        if self.deadline is None:
            return limit
        left = self.deadline - time.monotonic()
        if left <= 0:
            raise ProposerError("its share of the planning timeout is spent")
        return min(limit, left)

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
    `goal`: the goal it was made for when the proposer predicted one (the LLM's), else None
    (the task's); `reaches_goal`: its symbolic effects reach that goal from the detected state
    (set by `Proposer.propose`); `validated`: a plan validator already replayed it from the
    task's initial state to the task's goal (a classical planner's plan), so it is not
    replayed again."""

    skeleton: Skeleton
    proposer: str
    note: str = ""
    goal: Goal | None = None
    reaches_goal: bool = False
    validated: bool = False


@dataclass(frozen=True)
class Dropped:
    """A candidate a proposer produced but never offered the optimiser, and why."""

    candidate: str
    proposer: str
    reason: str


@dataclass(frozen=True)
class Message:
    """One message exchanged with an external model (role: system, user, assistant, or error
    for a failed call), kept so that a run can be audited."""

    role: str
    content: str


class Proposer(abc.ABC):
    """Yields skeletons for a task whose initial state is the detected one."""

    name: ClassVar[str]

    def __init__(self, config: ProposerConfig) -> None:
        self.config = config
        #: filled while proposing: candidates dropped with the reason, messages exchanged
        self.dropped: list[Dropped] = []
        self.transcript: list[Message] = []

    def propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        """Distinct, precondition-valid, bindable skeletons within the depth, best first.
        Whatever a proposer (or the symbolic model under it) cannot handle ends it with a
        ProposerError naming the construct, so that the planner goes on to the next one."""
        seen: set[Skeleton] = set()
        proposals = self._propose(task, bindings, transitions)
        while True:
            try:
                proposal = next(proposals, None)
                if proposal is None:
                    return
                skeleton = proposal.skeleton
                if skeleton in seen:
                    continue
                seen.add(skeleton)
                # A validated plan of the task's goal needs no replay.
                replay = not (proposal.validated and proposal.goal is None)
                reason, state = self._check(skeleton, bindings, transitions if replay else None)
            except ProposerError:
                raise
            except Exception as error:  # e.g. pddlgym: "Duplicate variables in predicates"
                text = " ".join(str(error).split()) or "no message"
                raise ProposerError(
                    f"cannot handle this task: {type(error).__name__}: {text}"
                ) from error
            if reason:
                self.drop(str(skeleton), reason)  # an invalid candidate is never optimised
                continue
            goal = proposal.goal if proposal.goal is not None else task.goal()
            reaches = state is None or goal.satisfied_by(state)
            yield replace(proposal, reaches_goal=reaches)

    def invalid(self, skeleton: Skeleton, bindings: Bindings, transitions: TransitionModel) -> str:
        """Why `skeleton` may not be optimised ("" when it may): too deep, not bindable to
        primitives, or a step whose preconditions fail in the state reached before it."""
        return self._check(skeleton, bindings, transitions)[0]

    def _check(
        self, skeleton: Skeleton, bindings: Bindings, transitions: TransitionModel | None
    ) -> tuple[str, SymbolicState | None]:
        """`invalid`'s reason, and the state the skeleton reaches (None when `transitions` is
        None: then it is not replayed, and only the depth and the bindings are checked)."""
        if len(skeleton) > self.config.depth:
            return f"{len(skeleton)} actions, deeper than the depth {self.config.depth}", None
        try:
            bindings.to_primitives(skeleton)
        except ValueError as error:
            return str(error), None
        if transitions is None:
            return "", None
        return transitions.replay(skeleton.actions)

    def drop(self, candidate: str, reason: str) -> None:
        self.dropped.append(Dropped(candidate, self.name, reason))

    @abc.abstractmethod
    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]: ...


def _plugin(name: str, loaded: object) -> type[Proposer]:
    """A proposer from another package's entry point: a Proposer subclass, named by it."""
    if not (isinstance(loaded, type) and issubclass(loaded, Proposer)):
        raise TypeError(f"{loaded!r} is not a subclass of p2p_tamp.proposers.Proposer")
    named = loaded.__dict__.get("name")
    if named is not None and named != name:
        raise ValueError(f"{loaded.__name__} is the proposer {named!r} already")
    loaded.name = name
    return loaded


#: Entry-point group of proposers from other packages (a Proposer subclass each).
PLUGIN_GROUP: Final = "p2p_tamp.proposers"
PROPOSERS: Registry[type[Proposer]] = Registry("proposer", PLUGIN_GROUP, _plugin)


def register_proposer(name: str) -> Callable[[type[Proposer]], type[Proposer]]:
    """Class decorator: make a proposer reachable by name (`p2p plan --proposer NAME`)."""

    def wrap(cls: type[Proposer]) -> type[Proposer]:
        PROPOSERS.add(name, cls)
        cls.name = name
        return cls

    return wrap


def proposer_names() -> tuple[str, ...]:
    return PROPOSERS.names()


#: The planner's fallback order (paper: the task planner, then search).
FALLBACK: Final = ("pddl", "enumerate")


def fallback_chain(first: str) -> tuple[str, ...]:
    """`first`, then the proposers after it in FALLBACK (an LLM proposer falls back to all)."""
    rest = FALLBACK[FALLBACK.index(first) + 1 :] if first in FALLBACK else FALLBACK
    return (first, *rest)


def build_proposer(name: str, config: ProposerConfig) -> Proposer:
    return PROPOSERS.get(name)(config)
